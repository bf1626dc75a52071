"""The SymPy engine: exact matrices (printing, symbolic parameters, small arms)."""
from __future__ import annotations

import sympy as sp

from ..symbolic import as_expr
from .base import Engine


class SympyEngine(Engine):
    name = "sympy"

    def matrix(self, rows):
        return sp.Matrix(rows)

    def zeros(self, r, c=1):
        return sp.zeros(r, c)

    def eye(self, n):
        return sp.eye(n)

    def hstack(self, blocks):
        return sp.Matrix.hstack(*blocks)

    def vstack(self, blocks):
        return sp.Matrix.vstack(*blocks)

    def const(self, m, symbols=None):
        return sp.Matrix(m) if isinstance(m, sp.MatrixBase) else as_expr(m)

    sin = staticmethod(sp.sin)
    cos = staticmethod(sp.cos)
    sqrt = staticmethod(sp.sqrt)
    atan2 = staticmethod(sp.atan2)
    acos = staticmethod(sp.acos)

    def if_else(self, cond, a, b):
        return sp.Piecewise((a, cond), (b, True))

    def jacobian(self, f, x):
        return sp.Matrix(f).jacobian(sp.Matrix(x))

    def solve(self, A, b):
        return A.LUsolve(b)

    def det(self, A):
        return A.det(method="berkowitz")
