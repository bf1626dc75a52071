"""Small dense linear algebra for identification, NumPy only."""
from __future__ import annotations

import numpy as np


def pivoted(A, k=None) -> list:
    """The column order of QR with column pivoting (Businger-Golub): each next column the one with the
    largest norm orthogonal to those before; the first ``k`` (default all). NumPy, modified Gram-Schmidt."""
    A = np.array(A, float)
    k = A.shape[1] if k is None else min(k, A.shape[1])
    left = list(range(A.shape[1]))
    order = []
    for _ in range(k):
        norms = np.linalg.norm(A[:, left], axis=0)
        j = left[int(np.argmax(norms))]
        order.append(j)
        left.remove(j)
        u = A[:, j] / max(np.linalg.norm(A[:, j]), 1e-300)
        for _ in range(2):                   # twice is enough (Kahan, Parlett)
            A[:, left] -= np.outer(u, u @ A[:, left])
    return order


def gram(A, B=None) -> np.ndarray:
    """``A^T A`` (or ``A^T B``) summed over blocks of rows small enough that the BLAS runs each product
    on one thread: on a machine whose cores are busy, multi-threaded BLAS on a tall matrix can be
    ten times slower than one thread, and the blocks cost nothing in arithmetic."""
    B = A if B is None else B
    B2 = B.reshape(B.shape[0], -1)
    rows = max(8, 200000 // max(A.shape[1] * B2.shape[1], 1))
    out = np.zeros((A.shape[1], B2.shape[1]))
    for s in range(0, A.shape[0], rows):
        out += A[s:s + rows].T @ B2[s:s + rows]
    return out if B.ndim == 2 else out[:, 0]


def _openblas():
    """``(get, set)`` of the thread count of NumPy's bundled OpenBLAS, or ``None`` (another BLAS)."""
    import ctypes
    import glob
    import os
    folder = os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs")
    for path in glob.glob(os.path.join(folder, "*openblas*")):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for suffix in ("scipy_openblas_%s_num_threads64_", "openblas_%s_num_threads64_", "openblas_%s_num_threads"):
            get, put = getattr(lib, suffix % "get", None), getattr(lib, suffix % "set", None)
            if get is not None and put is not None:
                put.argtypes = [ctypes.c_int]
                return get, put
    return None


_BLAS = []


class one_blas_thread:
    """``with one_blas_thread(): ...`` -- NumPy's OpenBLAS on one thread inside (products of tall
    blocks then run at full speed on a busy machine, see :func:`gram`); ``.active`` says whether it
    could (else :func:`gram`'s small blocks are the way)."""

    def __enter__(self):
        if not _BLAS:
            _BLAS.append(_openblas())
        self.lib = _BLAS[0]
        self.active = self.lib is not None
        if self.active:
            self.old = int(self.lib[0]())
            self.lib[1](1)
        return self

    def __exit__(self, *exc):
        if self.active:
            self.lib[1](self.old)
        return False
