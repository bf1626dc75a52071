"""The engine interface every algorithm in symkin is written against (see :mod:`symkin.engines`).

Algorithms never ask which engine they run on; they ask the engine: ``E.cross``, ``E.dot``,
``E.sign``, ``E.inv``, ``E.is_zero`` (a structural zero: an exact 0 constant), ``E.value`` (the
float of a constant, else ``None``), ``E.half`` (exact 1/2 in SymPy), ``E.clean`` (round-off of
constants snapped to 0 and +-1), and ``E.select`` for piecewise definitions (numeric engines pick
the branch; CasADi builds ``if_else``; SymPy picks when the conditions are decidable and takes the
generic branch when they are symbolic).
"""
from __future__ import annotations

#: constants within this of 0 or +-1 are round-off of exact values (``cos(pi/2) = 6e-17``)
CLEAN_TOL = 1e-14


def snap(f: float) -> float:
    """``f`` with round-off around 0 and +-1 removed (below :data:`CLEAN_TOL`)."""
    if abs(f) < CLEAN_TOL:
        return 0.0
    if abs(abs(f) - 1.0) < CLEAN_TOL:
        return 1.0 if f > 0 else -1.0
    return f


class Engine:
    name = "?"

    # --- construction -------------------------------------------------------
    def matrix(self, rows):
        """A matrix from a nested list (rows) of scalars."""
        raise NotImplementedError

    def column(self, items):
        return self.matrix([[x] for x in items])

    def as_column(self, v):
        """A list/tuple, a 1-D array or an n x 1 (or 1 x n) matrix as an n x 1 matrix."""
        if isinstance(v, (list, tuple)):
            return self.column(list(v))
        shape = tuple(v.shape)
        if len(shape) == 2 and shape[1] == 1:
            return v
        if len(shape) == 2 and shape[0] == 1:
            return v.T
        return self.column([v[i] for i in range(shape[0])])

    def rational(self, p: int, q: int):
        """``p / q``, exact where the engine is (SymPy)."""
        return p / q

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
    #: spec parameters stay symbols (SymPy: what a textbook prints); other engines take their values
    keeps_parameters = False

    #: a generic inverse is slow (SymPy decides each pivot's zero-ness by simplification, seconds for a
    #: symbolic 3 x 3): algorithms that know a closed-form inverse use it on this engine
    prefers_closed_inverse = False

    #: differentiate assembled expressions (CasADi's AD shares subexpressions) rather than their parts
    prefers_ad = False

    def jacobian(self, f, x):
        raise NotImplementedError

    def jvp(self, f, x, d):
        """``(df/dx) d``: the derivative of the column ``f`` along the direction ``d`` (a column like ``x``)."""
        return self.jacobian(f, x) @ d

    def diff(self, m, x):
        """``dm/dx`` of a matrix ``m`` by one scalar symbol ``x`` (same shape)."""
        raise NotImplementedError

    def solve(self, A, b):
        raise NotImplementedError

    def det(self, A):
        raise NotImplementedError

    def inv(self, A):
        raise NotImplementedError

    def simplify(self, x):
        """An algebraic clean-up where the engine has one (SymPy), else ``x``."""
        return x

    def mul(self, a, b):
        """The product ``a * b`` of two scalars."""
        return a * b

    def mm(self, A, B):
        """The matrix product ``A @ B``."""
        return A @ B

    # --- 3-vectors ------------------------------------------------------------
    def cross(self, a, b):
        raise NotImplementedError

    def dot(self, a, b):
        """``a . b`` of two columns, a scalar."""
        raise NotImplementedError

    # --- scalars, constants, branches --------------------------------------------
    half = 0.5

    def sign(self, x):
        raise NotImplementedError

    def fabs(self, x):
        raise NotImplementedError

    def fmax(self, a, b):
        raise NotImplementedError

    def logic_and(self, a, b):
        raise NotImplementedError

    def value(self, x):
        """The float value of a constant scalar, else ``None``."""
        raise NotImplementedError

    def is_symbols(self, x) -> bool:
        """Whether ``x`` is a column of the engine's own free symbols (CasADi SX: an expression graph
        that is a value, so what is built from it can be shared; False on the other engines)."""
        return False

    def is_zero(self, x) -> bool:
        """True when ``x`` is the constant 0 (a structural zero), never for a symbolic expression."""
        v = self.value(x)
        return v is not None and v == 0.0

    def clean(self, m):
        """Snap float round-off of constants (``cos(pi/2) = 6e-17``) to exact 0 and +-1 (:func:`snap`)."""
        raise NotImplementedError

    def select(self, cases, default):
        """A piecewise value: the first ``value()`` of ``cases = [(condition(), value()), ...]`` whose
        condition holds, else ``default()``. Thunks, so numeric engines compute only the branch taken."""
        for cond, value in cases:
            if bool(cond()):
                return value()
        return default()

    def sum_sq(self, v):
        return sum(v[i, 0] ** 2 for i in range(v.shape[0]))

    def shape(self, m):
        return tuple(m.shape)

    def __repr__(self):
        return f"<engine {self.name}>"
