"""The three expression engines behind one small interface.

Every algorithm in symkin (rigid-body maths, FK, Jacobians, Lagrange, RNEA, ...) is
written once against :class:`Engine` and runs with

* :data:`SYMPY`  -- exact SymPy matrices (printing, symbolic parameters, small arms),
* :data:`CASADI` -- CasADi SX (a shared expression DAG: fast build, codegen),
* :data:`NUMPY`  -- plain floats (numeric utilities, tests).

Matrices are always 2-D (a vector is n x 1), so slicing behaves the same in all three.
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from .expr import as_expr

try:  # casadi is a runtime dependency, but keep `import symkin` light
    import casadi as ca
except ImportError:  # pragma: no cover
    ca = None


class Engine:
    name = "?"

    # --- construction -------------------------------------------------------
    def matrix(self, rows):
        """A matrix from a nested list (rows) of scalars."""
        raise NotImplementedError

    def column(self, items):
        return self.matrix([[x] for x in items])

    def zeros(self, r, c=1):
        raise NotImplementedError

    def eye(self, n):
        raise NotImplementedError

    def hstack(self, blocks):
        raise NotImplementedError

    def vstack(self, blocks):
        raise NotImplementedError

    def const(self, m, symbols=None):
        """A constant SymPy matrix/expression converted into this engine."""
        raise NotImplementedError

    # --- scalar functions ---------------------------------------------------
    def sin(self, x):
        raise NotImplementedError

    def cos(self, x):
        raise NotImplementedError

    def sqrt(self, x):
        raise NotImplementedError

    def atan2(self, y, x):
        raise NotImplementedError

    def acos(self, x):
        raise NotImplementedError

    def if_else(self, cond, a, b):
        raise NotImplementedError

    # --- calculus and linear algebra ---------------------------------------
    def jacobian(self, f, x):
        raise NotImplementedError

    def solve(self, A, b):
        raise NotImplementedError

    def det(self, A):
        raise NotImplementedError

    def sum_sq(self, v):
        return sum(v[i, 0] ** 2 for i in range(v.shape[0]))

    def shape(self, m):
        return tuple(m.shape)

    def __repr__(self):
        return f"<engine {self.name}>"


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


class NumpyEngine(Engine):
    name = "numpy"

    def matrix(self, rows):
        return np.array(rows, dtype=float).reshape(len(rows), -1)

    def zeros(self, r, c=1):
        return np.zeros((r, c))

    def eye(self, n):
        return np.eye(n)

    def hstack(self, blocks):
        return np.hstack(blocks)

    def vstack(self, blocks):
        return np.vstack(blocks)

    def const(self, m, symbols=None):
        if isinstance(m, sp.MatrixBase):
            return np.array(m.evalf(), dtype=float)
        return float(m)

    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    sqrt = staticmethod(np.sqrt)
    atan2 = staticmethod(np.arctan2)

    @staticmethod
    def acos(x):
        return math.acos(min(1.0, max(-1.0, float(x))))

    def if_else(self, cond, a, b):
        return a if cond else b

    def jacobian(self, f, x):  # pragma: no cover - numeric engine has no symbols
        raise TypeError("the numpy engine cannot differentiate; use sympy or casadi")

    def solve(self, A, b):
        return np.linalg.solve(A, b)

    def det(self, A):
        return float(np.linalg.det(A))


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


SYMPY = SympyEngine()
NUMPY = NumpyEngine()
CASADI = CasadiEngine()


def engine_of(*xs) -> Engine:
    """The engine an argument belongs to: CasADi beats SymPy beats NumPy."""
    found = NUMPY
    for x in xs:
        if ca is not None and isinstance(x, (ca.SX, ca.MX, ca.DM)):
            return CASADI
        if isinstance(x, (sp.Basic, sp.MatrixBase)):
            found = SYMPY
        elif isinstance(x, (list, tuple)):
            sub = engine_of(*x) if x else NUMPY
            if sub is CASADI:
                return CASADI
            if sub is SYMPY:
                found = SYMPY
    return found
