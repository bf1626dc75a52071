"""SymPy helpers: model constants as SymPy numbers (:func:`number`, :func:`as_expr`) and a cheap, bounded
simplification of results (:func:`tidy`; the full textbook forms are the printer's job)."""
from __future__ import annotations

import math

import sympy as sp


def number(x) -> sp.Expr:
    """A Python number as a SymPy number (integers stay exact)."""
    if isinstance(x, bool):
        raise TypeError("booleans are not numbers here")
    if isinstance(x, int):
        return sp.Integer(x)
    if not math.isfinite(x):
        raise ValueError(f"{x} is not a finite number")
    if float(x).is_integer() and abs(x) < 1e15:
        return sp.Integer(int(x))
    return sp.Float(x)


def homogeneous(R, p) -> sp.Matrix:
    """The 4x4 transform of a numeric rotation ``R`` (3x3) and translation ``p`` (3), as SymPy numbers."""
    T = sp.eye(4)
    for r in range(3):
        for c in range(3):
            T[r, c] = number(float(R[r][c]))
        T[r, 3] = number(float(p[r]))
    return T


def as_expr(x) -> sp.Basic:
    """A model constant as a SymPy object: SymPy objects pass, Python numbers convert.

    Strings are refused: user text goes through :func:`parse_value`, never ``sympify``.
    """
    if isinstance(x, sp.Basic):
        return x
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return number(x)
    raise TypeError(f"expected a SymPy expression or a number, got {type(x).__name__}")


# entries with more operations than this are returned as they are (simplifying them costs more
# than it is worth, and large arms would hang)
TIDY_LIMIT = 400


def tidy(value):
    """``expand`` then ``trigsimp`` of every entry small enough (else as is); matrices and lists too."""
    def one(e):
        e = as_expr(e)
        if sp.count_ops(e) > TIDY_LIMIT:
            return e
        e2 = sp.expand(e)
        if sp.count_ops(e2) > TIDY_LIMIT:
            return e
        return sp.trigsimp(e2)
    if isinstance(value, sp.MatrixBase):
        return value.applyfunc(one)
    if isinstance(value, list):
        return [tidy(v) for v in value]
    return one(value)
