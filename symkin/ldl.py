"""Small dense linear algebra written on scalars, so that it runs in every engine and unrolls into
one SX graph: the ``L D L^T`` factors and solve of a symmetric positive definite system (forward
dynamics, the inverse mass matrix, damped least squares)."""
from __future__ import annotations


def ldl_factor(M):
    """``M = L D L^T`` of a symmetric positive definite ``M`` (nested lists): ``(L, D)``, ``L`` unit lower."""
    n = len(M)
    L = [[0] * n for _ in range(n)]
    D = [0] * n
    for j in range(n):
        D[j] = M[j][j] - sum((L[j][k] * L[j][k] * D[k] for k in range(j)), 0)
        for i in range(j + 1, n):
            L[i][j] = (M[i][j] - sum((L[i][k] * L[j][k] * D[k] for k in range(j)), 0)) / D[j]
    return L, D


def ldl_solve(M, b, factors=None):
    """Solve ``M x = b`` for a symmetric positive definite ``M`` (nested lists) by ``L D L^T``."""
    n = len(b)
    L, D = factors or ldl_factor(M)
    y = [0] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), 0)
    x = [0] * n
    for i in range(n - 1, -1, -1):
        x[i] = y[i] / D[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), 0)
    return x
