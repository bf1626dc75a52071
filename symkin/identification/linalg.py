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
