"""The engine interface every algorithm in symkin is written against (see :mod:`symkin.engines`)."""
from __future__ import annotations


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
