"""Numbers as a textbook prints them: float round-off chopped relative to the expression's magnitude,
integer-valued floats as integers, ``3.3e-5`` in text and ``3.3 \\times 10^{-5}`` in LaTeX.

Printing is a view: :func:`clean` changes only floats that cannot matter at the expression's scale
(``4.9e-12`` beside entries of size 1, the ``cos`` of a URDF's ``rpy = 1.57079632679``), and floats
that *are* integers (``1.0 d_3`` prints as ``d_3``). Rationals the spec wrote (``a1/2``, ``pi/2``)
are exact SymPy numbers already and stay so; a float ``0.5`` stays ``0.5``.
"""
from __future__ import annotations

import math

import sympy as sp

from ..symbolic import as_expr

#: relative size below which a float is round-off (float terms that cancelled leave ~1e-16 of the
#: terms they came from; a robot's own numbers are never 1e-11 of the largest one in an expression)
REL_ROUNDOFF = 1e-11
SIGNIFICANT = 6


def largest_number(expr) -> float:
    """The largest magnitude of a finite number in ``expr`` (a matrix: over all entries)."""
    if isinstance(expr, sp.MatrixBase):
        return max((largest_number(e) for e in expr), default=0.0)
    return max((abs(float(f)) for f in as_expr(expr).atoms(sp.Number) if f.is_finite), default=0.0)


def clean(expr, scale: float | None = None, rel: float = REL_ROUNDOFF):
    """Floats below ``rel * scale`` become 0 and floats within ``rel`` of an integer become that
    integer. ``scale`` defaults to the largest number of ``expr`` (of the whole matrix for a matrix),
    at least 1, since a number of order one is what a float next to a symbol multiplies."""
    if isinstance(expr, sp.MatrixBase):
        s = max(largest_number(expr), 1.0) if scale is None else scale
        return expr.applyfunc(lambda e: clean(e, s, rel))
    if isinstance(expr, (list, tuple)):
        return type(expr)(clean(e, scale, rel) for e in expr)
    expr = as_expr(expr)
    floats = expr.atoms(sp.Float)
    if not floats:
        return expr
    s = max(largest_number(expr), 1.0) if scale is None else scale
    reps = {}
    for f in floats:
        v = float(f)
        if abs(v) < rel * s:
            reps[f] = sp.Integer(0)
        elif abs(v) < 1e15 and abs(v - round(v)) <= rel * max(1.0, abs(v)):
            reps[f] = sp.Integer(int(round(v)))
    return expr.xreplace(reps) if reps else expr


def _mantissa_exponent(v: float):
    """``(mantissa text, exponent or None)`` at :data:`SIGNIFICANT` digits, as ``%g`` would choose."""
    s = f"{v:.{SIGNIFICANT}g}"
    if "e" not in s:
        return s, None
    m, e = s.split("e")
    return m, int(e)


def _finite(v) -> float:
    v = float(v)
    if not math.isfinite(v):
        raise OverflowError(f"a number of the equations is {v} (an overflow of the model's values)")
    return v


def float_text(v: float) -> str:
    """``3.3e-5``, ``0.4318``, ``62.6111``, ``1.2e+7`` -> ``1.2e7``; integer floats as ``2.0``.
    A value that is not finite is an ``OverflowError`` (never printed as ``inf`` or ``nan``)."""
    v = _finite(v)
    if v == int(v) and abs(v) < 1e6:
        return f"{int(v)}.0"
    m, e = _mantissa_exponent(v)
    return m if e is None else f"{m}e{e}"


def float_latex(v: float) -> str:
    """``3.3 \\times 10^{-5}``; plain decimals as they are (not finite: ``OverflowError``)."""
    v = _finite(v)
    if v == int(v) and abs(v) < 1e6:
        return f"{int(v)}.0"
    m, e = _mantissa_exponent(v)
    if e is None:
        return m
    if m in ("1", "-1"):
        return ("-" if m == "-1" else "") + "10^{%d}" % e
    return r"%s \times 10^{%d}" % (m, e)
