"""SymPy's small-matrix arithmetic on SymPy *numbers*, without SymPy's matrix bookkeeping.

Loading a description builds a few 3x3 and 4x4 products per joint and link (an ``<origin>``, a link's
inertial moved into its body's frame); with numeric entries SymPy's ``Matrix`` spends most of that
time converting between its representations, not multiplying. The functions here do the same scalar
operations in the same order as ``sympy.Matrix`` does for numeric entries (a product's terms in
ascending index order summed with ``Add``, zero entries skipped, a zero result stored as ``0``,
``M / s`` as ``M * (1 / s)``, ``A - B`` as ``A + (-1) B``), so every entry is the same SymPy number,
and only a caller with numeric entries uses them (:func:`numeric`).
"""
from __future__ import annotations

import sympy as sp

_ZERO = sp.S.Zero


def numeric(*matrices) -> bool:
    """Every entry of every matrix (or scalar) is a SymPy number."""
    for m in matrices:
        items = m if isinstance(m, sp.MatrixBase) else [m]
        if not all(isinstance(x, sp.Number) for x in items):
            return False
    return True


def rows(M) -> list:
    """A SymPy matrix as a list of rows."""
    return M.tolist()


def _z(x):
    """A result as SymPy's sparse matrices store it: a zero (``bool`` false, ``0.0`` included) is ``0``."""
    return _ZERO if not x else x


def _nz(x) -> bool:
    """``x != 0`` of a SymPy number, as SymPy decides which entries a matrix stores (``Float(0.0) != 0``
    holds), without SymPy's slow comparison."""
    return bool(x) or isinstance(x, sp.Float)


def mul(A, B) -> list:
    n, k, m = len(A), len(B), len(B[0])
    out = []
    for i in range(n):
        Ai = A[i]
        row = []
        for j in range(m):
            terms = [Ai[t] * B[t][j] for t in range(k) if _nz(Ai[t]) and _nz(B[t][j])]
            row.append(_ZERO if not terms else _z(terms[0] if len(terms) == 1 else sp.Add(*terms)))
        out.append(row)
    return out


def add(A, B) -> list:
    return [[_z(a + b) if _nz(a) and _nz(b) else (a if _nz(a) else b) for a, b in zip(ra, rb)]
            for ra, rb in zip(A, B)]


def scale(A, s) -> list:
    """``A * s`` (SymPy's scalar product: each nonzero entry times ``s``)."""
    return [[_z(a * s) if _nz(a) else _ZERO for a in r] for r in A]


def rscale(s, A) -> list:
    """``s * A``."""
    return [[_z(s * a) if _nz(a) else _ZERO for a in r] for r in A]


def sub(A, B) -> list:
    return add(A, scale(B, sp.S.NegativeOne))


def transpose(A) -> list:
    return [list(c) for c in zip(*A)]


def matrix(A) -> sp.Matrix:
    return sp.Matrix(len(A), len(A[0]), [x for r in A for x in r])


def block(A, r0, r1, c0, c1) -> list:
    """``A[r0:r1, c0:c1]``."""
    return [r[c0:c1] for r in A[r0:r1]]


def entry(A, i, j):
    return A[i][j]


def eye(n) -> list:
    return [[sp.S.One if i == j else _ZERO for j in range(n)] for i in range(n)]


class SympyMatrices:
    """The functions above (``rows`` ... ``eye``) as SymPy's own matrix arithmetic: a formula written once
    over either runs on symbolic matrices with this class and on numeric ones with this module."""
    rows = matrix = staticmethod(lambda M: M)
    mul = staticmethod(lambda A, B: A * B)
    add = staticmethod(lambda A, B: A + B)
    sub = staticmethod(lambda A, B: A - B)
    scale = staticmethod(lambda A, s: A * s)
    rscale = staticmethod(lambda s, A: s * A)
    transpose = staticmethod(lambda A: A.T)
    block = staticmethod(lambda A, r0, r1, c0, c1: A[r0:r1, c0:c1])
    entry = staticmethod(lambda A, i, j: A[i, j])
    eye = staticmethod(sp.eye)


def _rot(t, axis):
    c, s = sp.cos(t), sp.sin(t)
    if axis == "x":
        m = [[1, 0, 0], [0, c, -s], [0, s, c]]
    elif axis == "y":
        m = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    else:
        m = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    return [[sp.sympify(x) for x in r] for r in m]


def xyz_rpy_numbers(xyz, rpy) -> sp.Matrix:
    """:func:`symkin.lie.xyz_rpy` of SymPy numbers (URDF's ``<origin>``), entry for entry the same matrix."""
    R = mul(mul(_rot(rpy[2], "z"), _rot(rpy[1], "y")), _rot(rpy[0], "x"))
    return sp.Matrix(4, 4, [*R[0], xyz[0], *R[1], xyz[1], *R[2], xyz[2], 0, 0, 0, sp.S.One])
