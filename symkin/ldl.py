"""Small dense linear algebra written on scalars, so that it runs in every engine and unrolls into
one SX graph: the ``L D L^T`` factors and solve of a symmetric positive definite system (forward
dynamics, the inverse mass matrix, damped least squares)."""
from __future__ import annotations


def ldl_factor(M, shared=False):
    """``M = L D L^T`` of a symmetric positive definite ``M`` (nested lists): ``(L, D)``, ``L`` unit lower.

    ``shared``: the products ``L[j][k] D[k]`` are formed once per column and reused by every row (one
    multiplication per term instead of two, and one division per column): the form of the tree solves;
    the default keeps the unrolled graph of the serial chains' forward dynamics as it is."""
    n = len(M)
    L = [[0] * n for _ in range(n)]
    D = [0] * n
    if shared:
        LD = [[0] * n for _ in range(n)]                   # LD[j][k] = L[j][k] D[k]
        for j in range(n):
            D[j] = M[j][j] - sum((L[j][k] * LD[j][k] for k in range(j)), 0)
            inv = 1 / D[j]
            for i in range(j + 1, n):
                LD[i][j] = M[i][j] - sum((L[i][k] * LD[j][k] for k in range(j)), 0)
                L[i][j] = LD[i][j] * inv
        return L, D
    for j in range(n):
        D[j] = M[j][j] - sum((L[j][k] * L[j][k] * D[k] for k in range(j)), 0)
        for i in range(j + 1, n):
            L[i][j] = (M[i][j] - sum((L[i][k] * L[j][k] * D[k] for k in range(j)), 0)) / D[j]
    return L, D


def elimination_order(n, parents):
    """The elimination order of the ``n x n`` mass matrix of a tree of bodies (``parents[i]``: the parent
    body of body ``i``, -1 at the root; bodies and coordinates in tree order): ``None`` (natural) for a
    serial chain, whose ``M`` is dense anyway; else the reversed order, children before parents, which
    factors without fill-in (Featherstone's ``L^T D L``: the branches of a tree stay decoupled)."""
    if all(p == i - 1 for i, p in enumerate(parents)):
        return None
    return list(range(n - 1, -1, -1))


def ldl_solve(M, b, factors=None, order=None):
    """Solve ``M x = b`` for a symmetric positive definite ``M`` (nested lists) by ``L D L^T``;
    ``order``: the elimination order (a permutation of the rows, :func:`elimination_order`)."""
    if order is not None:
        p = list(order)
        Mp = [[M[i][j] for j in p] for i in p]
        xp = ldl_solve(Mp, [b[i] for i in p], factors or ldl_factor(Mp, shared=True))
        x = [0] * len(b)
        for i, pi in enumerate(p):
            x[pi] = xp[i]
        return x
    n = len(b)
    L, D = factors or ldl_factor(M)
    y = [0] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), 0)
    x = [0] * n
    for i in range(n - 1, -1, -1):
        x[i] = y[i] / D[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), 0)
    return x


def ldl_forward(L, b):
    """``y`` with ``L y = b`` (``L`` unit lower, nested lists)."""
    y = [0] * len(b)
    for i in range(len(b)):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), 0)
    return y


def ldl_backward(L, D, y):
    """``x`` with ``D L^T x = y``: the second half of :func:`ldl_solve`."""
    n = len(y)
    x = [0] * n
    for i in range(n - 1, -1, -1):
        x[i] = y[i] / D[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), 0)
    return x


def kkt_solve(M, Phi, r, gamma, order=None):
    """``(x, lam)`` of the saddle-point system ``M x = r + Phi^T lam``, ``Phi x = gamma`` (``M``: n x n
    symmetric positive definite, ``Phi``: m x n of full row rank; nested lists) by the Schur complement
    on the factors of ``M``: with ``M = L D L^T`` and ``Y = L^-1 Phi^T``, ``K = Y^T D^-1 Y = Phi M^-1 Phi^T``,
    ``K lam = gamma - Phi M^-1 r`` (``K`` by ``L D L^T`` too) and ``x = L^-T D^-1 (L^-1 r + Y lam)``.

    ``order`` (a permutation of ``range(n)``) is the elimination order: for the mass matrix of a tree,
    children before parents (the reversed joint order) factors without fill-in (Featherstone's
    ``L^T D L``), so the structural zeros of ``M`` and ``Phi`` stay zeros in the unrolled graph."""
    n, m = len(r), len(gamma)
    p = list(order) if order is not None else list(range(n))
    L, D = ldl_factor([[M[i][j] for j in p] for i in p], shared=True)
    Y = [ldl_forward(L, [Phi[k][i] for i in p]) for k in range(m)]          # column k of L^-1 Phi^T
    z = ldl_forward(L, [r[i] for i in p])
    Di = [1 / d for d in D]                                               # n divisions, then products
    Dz = [z[i] * Di[i] for i in range(n)]
    DY = [[Y[k][i] * Di[i] for i in range(n)] for k in range(m)]
    K = [[0] * m for _ in range(m)]
    for a in range(m):
        for b in range(a, m):
            K[a][b] = K[b][a] = sum((DY[a][i] * Y[b][i] for i in range(n)), 0)
    rhs = [gamma[k] - sum((Y[k][i] * Dz[i] for i in range(n)), 0) for k in range(m)]
    lam = ldl_solve(K, rhs, ldl_factor(K, shared=True))
    w = [Dz[i] + sum((DY[k][i] * lam[k] for k in range(m)), 0) for i in range(n)]       # D^-1 (z + Y lam)
    xp = ldl_backward(L, [1] * n, w)
    x = [0] * n
    for i, pi in enumerate(p):
        x[pi] = xp[i]
    return x, lam
