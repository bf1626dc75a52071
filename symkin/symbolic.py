"""Cheap, bounded simplification of SymPy results (the full textbook forms are the printer's job)."""
from __future__ import annotations

import sympy as sp

from .expr import as_expr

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
