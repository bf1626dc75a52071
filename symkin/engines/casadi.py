"""The CasADi SX engine: a shared expression DAG (fast build, derivatives, code generation)."""
from __future__ import annotations

import casadi as ca
import sympy as sp

from ..sympy_helpers import as_expr
import numpy as np

from .base import Engine, snap


def _is_scalar(e) -> bool:
    """A Python number or a 1 x 1 CasADi value (a block of a matrix's rows may be neither)."""
    return isinstance(e, (int, float)) or (isinstance(e, (ca.SX, ca.DM, ca.MX)) and e.is_scalar())


class CasadiEngine(Engine):
    name = "casadi"

    def matrix(self, rows):
        # scalars (the usual case): one vertcat of every entry, reshaped; CasADi builds the same matrix
        # as the rows' horzcats stacked, with one call into it instead of one per row
        # (3 x 3: 82 instead of 116 us, a 6 x 1 column 43 instead of 187, the check of the entries included)
        c = len(rows[0]) if rows else 0
        if c and all(len(row) == c for row in rows) and all(_is_scalar(e) for row in rows for e in row):
            flat = ca.vertcat(*[e for row in rows for e in row])
            return flat if c == 1 else ca.reshape(flat, c, len(rows)).T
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
            if m.rows and m.cols and not m.free_symbols:        # numbers (most constants): one conversion
                return ca.SX(np.array(m.tolist(), dtype=float))
            return self.matrix([[self._scalar(e, symbols) for e in row] for row in m.tolist()])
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

    prefers_ad = True

    def jacobian(self, f, x):
        return ca.jacobian(f, x)

    def jvp(self, f, x, d):          # forward mode: one sweep, not the whole Jacobian
        return ca.jtimes(f, x, d)

    def diff(self, m, x):
        return ca.reshape(ca.jacobian(ca.vec(m), x), m.shape[0], m.shape[1])

    def solve(self, A, b):
        return ca.solve(A, b)

    def det(self, A):
        return ca.det(A)

    def inv(self, A):
        return ca.inv(A)

    def cross(self, a, b):
        return ca.cross(a, b)

    def dot(self, a, b):
        return ca.dot(a, b)

    sign = staticmethod(lambda x: ca.sign(x))
    fabs = staticmethod(lambda x: ca.fabs(x))
    fmax = staticmethod(lambda a, b: ca.fmax(a, b))
    logic_and = staticmethod(lambda a, b: ca.logic_and(a, b))

    def value(self, x):
        try:
            x = ca.SX(x)
        except (NotImplementedError, TypeError, RuntimeError):
            return None
        return float(x) if x.is_constant() else None

    def is_symbols(self, x) -> bool:
        return isinstance(x, ca.SX) and x.is_valid_input()

    def is_zero(self, x) -> bool:
        try:
            return bool(ca.SX(x).is_zero())
        except (NotImplementedError, TypeError, RuntimeError):
            return False

    def clean(self, m):
        m = ca.SX(m)
        if m.is_constant():           # the usual case: one conversion instead of a loop over entries
            return ca.SX(np.vectorize(snap, otypes=[float])(np.array(ca.DM(m))))
        out = ca.SX(m)
        for i in range(m.shape[0]):
            for j in range(m.shape[1]):
                if m[i, j].is_constant():
                    out[i, j] = snap(float(m[i, j]))
        return out

    def select(self, cases, default):
        """Every branch is built (SX has no lazy branches): ``if_else(c1, v1, if_else(c2, v2, ... default))``;
        branches must be finite wherever their condition is false (guard denominators)."""
        out = default()
        for cond, value in reversed(list(cases)):
            out = ca.if_else(cond(), value(), out)
        return out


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


def bound_buffers(F):
    """``(run, inputs, output)``: ``F``'s evaluation buffer bound to NumPy arrays, one per input and
    one for the first output (their nonzeros, column-major); ``run()`` evaluates in place, with no
    DM conversion (the way to call a large mapped function)."""
    buf, run = F.buffer()
    inputs = [np.zeros(F.nnz_in(i)) for i in range(F.n_in())]
    output = np.zeros(F.nnz_out(0))
    for i, a in enumerate(inputs):
        buf.set_arg(i, memoryview(a))
    buf.set_res(0, memoryview(output))
    return (buf, run), inputs, output
