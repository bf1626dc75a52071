"""The CasADi SX engine: a shared expression DAG (fast build, derivatives, code generation)."""
from __future__ import annotations

import casadi as ca
import sympy as sp

from ..symbolic import as_expr
from .base import Engine


class CasadiEngine(Engine):
    name = "casadi"

    def matrix(self, rows):
        return ca.vertcat(*[ca.horzcat(*row) for row in rows])

    def zeros(self, r, c=1):
        return ca.SX.zeros(r, c)

    def eye(self, n):
        return ca.SX.eye(n)

    def hstack(self, blocks):
        return ca.horzcat(*blocks)

    def vstack(self, blocks):
        return ca.vertcat(*blocks)

    def const(self, m, symbols=None):
        """``symbols`` maps SymPy symbols to SX (free parameters) when ``m`` holds any."""
        if isinstance(m, sp.MatrixBase):
            return self.matrix([[self._scalar(m[i, j], symbols) for j in range(m.shape[1])]
                                for i in range(m.shape[0])])
        return self._scalar(m, symbols)

    @staticmethod
    def _scalar(e, symbols):
        e = as_expr(e)
        if not e.free_symbols:
            return ca.SX(float(e))
        return sympy_to_casadi(e, symbols or {})

    sin = staticmethod(lambda x: ca.sin(x))
    cos = staticmethod(lambda x: ca.cos(x))
    sqrt = staticmethod(lambda x: ca.sqrt(x))
    atan2 = staticmethod(lambda y, x: ca.atan2(y, x))
    acos = staticmethod(lambda x: ca.acos(x))

    def if_else(self, cond, a, b):
        return ca.if_else(cond, a, b)

    def jacobian(self, f, x):
        return ca.jacobian(f, x)

    def solve(self, A, b):
        return ca.solve(A, b)

    def det(self, A):
        return ca.det(A)


def sympy_to_casadi(e, symbols):
    """Convert a (small) SymPy expression into CasADi, mapping symbols by ``symbols``.

    Only the operations that spec expressions and model constants contain are
    supported; this is a tree walk, not a string round trip.
    """
    if e.is_Number or e in (sp.pi, sp.E):
        return ca.SX(float(e))
    if e.is_Symbol:
        if e not in symbols:
            raise KeyError(f"no value for symbol {e}")
        return symbols[e]
    args = [sympy_to_casadi(a, symbols) for a in e.args]
    if e.is_Add:
        out = args[0]
        for a in args[1:]:
            out = out + a
        return out
    if e.is_Mul:
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if e.is_Pow:
        base, ex = e.args
        if ex == sp.Rational(1, 2):
            return ca.sqrt(args[0])
        if ex.is_Integer and int(ex) == 2:
            return args[0] * args[0]
        return args[0] ** args[1]
    funcs = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.Abs: ca.fabs}
    if e.func in funcs:
        return funcs[e.func](args[0])
    raise TypeError(f"cannot convert {e} to CasADi")
