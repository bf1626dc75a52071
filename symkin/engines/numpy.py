"""The NumPy engine: plain floats (numeric utilities, tests)."""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from .base import Engine, snap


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

    def inv(self, A):
        return np.linalg.inv(A)

    def cross(self, a, b):
        return np.cross(a, b, axis=0)

    def dot(self, a, b):
        return float((np.asarray(a).T @ np.asarray(b))[0, 0])

    sign = staticmethod(np.sign)
    fabs = staticmethod(abs)

    @staticmethod
    def fmax(a, b):
        return max(a, b)

    @staticmethod
    def logic_and(a, b):
        return bool(a) and bool(b)

    def as_column(self, v):
        return np.asarray(v, dtype=float).reshape(-1, 1)

    def value(self, x):
        return float(x)

    def clean(self, m):
        if np.isscalar(m):
            return snap(float(m))
        return np.vectorize(snap, otypes=[float])(np.asarray(m, dtype=float))
