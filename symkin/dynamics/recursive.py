"""Recursive rigid-body algorithms: RNEA, CRBA, the Coriolis matrix, forward dynamics.

Written once against :mod:`symkin.engines` on 3-vectors (engine columns, 3 x 1) and 3 x 3
matrices, so they run with SymPy (exact), CasADi SX (the fast functions) and NumPy (floats).
CasADi's and SymPy's automatic ``0 * x = 0``, ``1 * x = x`` simplifications drop every
structural zero of a joint axis or of a constant transform, which is what makes the SX
functions small; constants are cleaned of round-off (``cos(pi/2) = 6e-17`` becomes 0) for that.

Body ``i`` lives in the moving joint frame of joint ``i`` (:mod:`symkin.dynamics.tree`); the
spatial algebra is :mod:`symkin.dynamics.spatial`.

The Coriolis matrix is the recursive algorithm of Echeandia and Wensing (2021, "Numerical
methods to compute the Coriolis matrix and Christoffel symbols for rigid-body systems",
Algorithm 1; Pinocchio's ``computeCoriolisMatrix`` computes the same matrix in world axes).
It equals the matrix of Christoffel symbols of ``M`` without differentiating ``M``.
"""
from __future__ import annotations

import sympy as sp

from ..engines import SYMPY
from ..lie import hat
from .spatial import Inertia, add6, cross_force, cross_motion, dot6, force_to_parent, motion_to_child, scale6, sub6
from .tree import Body, Kinematics, Tree, _zeros3, compile_tree  # noqa: F401  (re-exported)

def rnea(tree: Tree, q, qd=None, qdd=None, gravity=True, kin: Kinematics | None = None):
    """Inverse dynamics of the rigid bodies, ``M_rb qdd + C qd + g`` (no motor inertia or friction).

    ``qd``/``qdd`` ``None`` mean zero; ``gravity=False`` leaves ``g`` out. Returns a list.
    """
    E = tree.E
    n = tree.n
    if kin is None or (qd is not None and kin.v is None):
        kin = Kinematics(tree, q, qd)
    a_prev = (-tree.gravity if gravity else _zeros3(E), _zeros3(E))
    forces = []
    for i, b in enumerate(tree.bodies):
        R, p = kin.X[i]
        a = motion_to_child(R, p, a_prev)
        if qdd is not None:
            a = add6(a, scale6(qdd[i], b.S))
        if qd is not None:
            vi = kin.v[i]
            a = add6(a, cross_motion(vi, scale6(qd[i], b.S)))
            f = b.inertia.body_force(a, vi)
        else:
            f = b.inertia.times(a)
        forces.append(f)
        a_prev = a
    tau = [0] * n
    for i in range(n - 1, -1, -1):
        tau[i] = dot6(tree.bodies[i].S, forces[i])
        if i > 0:
            R, p = kin.X[i]
            forces[i - 1] = add6(forces[i - 1], force_to_parent(R, p, forces[i]))
    return tau


def crba(tree: Tree, q, kin: Kinematics | None = None):
    """The rigid-body mass matrix (nested lists, symmetric) by composite rigid bodies."""
    E = tree.E
    n = tree.n
    kin = kin or Kinematics(tree, q)
    M = [[0] * n for _ in range(n)]
    IC = [b.inertia for b in tree.bodies]
    for j in range(n - 1, -1, -1):
        F = IC[j].times(tree.bodies[j].S)
        M[j][j] = dot6(tree.bodies[j].S, F)
        for i in range(j, 0, -1):
            R, p = kin.X[i]
            F = force_to_parent(R, p, F)
            M[i - 1][j] = M[j][i - 1] = dot6(tree.bodies[i - 1].S, F)
        if j > 0:
            R, p = kin.X[j]
            IC[j - 1] = IC[j - 1] + IC[j].to_parent(E, R, p)
    return M


def coriolis_matrix(tree: Tree, q, qd, kin: Kinematics | None = None):
    """The Coriolis matrix ``C(q, qd)``, ``C_ij = sum_k Gamma_ijk qd_k`` (Christoffel symbols of M).

    Echeandia & Wensing's Algorithm 1, with the composite ``B = (Idot + (I v) xbar*) / 2``
    carried as an inertia rate ``Idot`` and a momentum ``I v`` (ten plus six numbers per body):
    ``B S = (Idot S + S x* (I v)) / 2`` and ``B^T S = (Idot S - S x* (I v)) / 2``.
    """
    E = tree.E
    n = tree.n
    if kin is None or kin.v is None:
        kin = Kinematics(tree, q, qd)
    half = sp.Rational(1, 2) if E is SYMPY else 0.5
    bodies = tree.bodies
    Sdot = [cross_motion(kin.v[i], b.S) for i, b in enumerate(bodies)]
    IC = [b.inertia for b in bodies]
    ID = [b.inertia.rate(E, kin.v[i]) for i, b in enumerate(bodies)]   # composite d/dt I
    H = [b.inertia.times(kin.v[i]) for i, b in enumerate(bodies)]      # composite momentum
    C = [[0] * n for _ in range(n)]
    for j in range(n - 1, -1, -1):
        S = bodies[j].S
        hIdS = scale6(half, ID[j].times(S))
        hSxH = scale6(half, cross_force(S, H[j]))
        F1 = add6(add6(IC[j].times(Sdot[j]), hIdS), hSxH)     # IC Sdot + B S
        F2 = IC[j].times(S)                                   # IC S
        F3 = sub6(hIdS, hSxH)                                 # B^T S
        C[j][j] = dot6(S, F1)
        for i in range(j, 0, -1):
            R, p = kin.X[i]
            F1, F2, F3 = (force_to_parent(R, p, F) for F in (F1, F2, F3))
            k = i - 1
            C[k][j] = dot6(bodies[k].S, F1)
            C[j][k] = dot6(Sdot[k], F2) + dot6(bodies[k].S, F3)
        if j > 0:
            R, p = kin.X[j]
            IC[j - 1] = IC[j - 1] + IC[j].to_parent(E, R, p)
            ID[j - 1] = ID[j - 1] + ID[j].to_parent(E, R, p)
            H[j - 1] = add6(H[j - 1], force_to_parent(R, p, H[j]))
    return C


def _motion_matrix(E, R, p):
    """6x6 ``X`` with ``v_child = X v_parent`` (so ``f_parent = X^T f_child``)."""
    Rt = R.T
    return E.vstack([E.hstack([Rt, -(Rt @ hat(p, E))]), E.hstack([E.zeros(3, 3), Rt])])


def _inertia_matrix(E, I: Inertia):
    H = hat(I.h, E)
    return E.vstack([E.hstack([I.m * E.eye(3), -H]), E.hstack([H, I.Io])])


def _col6(E, a):
    return E.vstack([a[0], a[1]])


def aba(tree: Tree, q, qd, tau, armature=None, kin: Kinematics | None = None):
    """Forward dynamics by Featherstone's articulated-body algorithm: ``qdd`` (a list) with
    ``(M_rb + diag(armature)) qdd + C qd + g = tau`` (subtract friction from ``tau`` first)."""
    E = tree.E
    n = tree.n
    if kin is None or kin.v is None:
        kin = Kinematics(tree, q, qd)
    bodies = tree.bodies
    X = [_motion_matrix(E, *kin.X[i]) for i in range(n)]
    S = [_col6(E, b.S) for b in bodies]
    c = [_col6(E, cross_motion(kin.v[i], scale6(qd[i], b.S))) for i, b in enumerate(bodies)]
    IA = [_inertia_matrix(E, b.inertia) for b in bodies]
    pA = [_col6(E, cross_force(kin.v[i], b.inertia.times(kin.v[i]))) for i, b in enumerate(bodies)]
    U, D, u = [None] * n, [None] * n, [None] * n
    for i in range(n - 1, -1, -1):
        U[i] = IA[i] @ S[i]
        D[i] = (S[i].T @ U[i])[0, 0] + (0 if armature is None else armature[i])
        u[i] = tau[i] - (S[i].T @ pA[i])[0, 0]
        if i > 0:
            Ia = IA[i] - (U[i] @ U[i].T) / D[i]
            pa = pA[i] + Ia @ c[i] + U[i] * (u[i] / D[i])
            IA[i - 1] = IA[i - 1] + X[i].T @ Ia @ X[i]
            pA[i - 1] = pA[i - 1] + X[i].T @ pa
    qdd = [0] * n
    a_prev = E.vstack([-tree.gravity, E.zeros(3, 1)])
    for i in range(n):
        a = X[i] @ a_prev + c[i]
        qdd[i] = (u[i] - (U[i].T @ a)[0, 0]) / D[i]
        a_prev = a + S[i] * qdd[i]
    return qdd


def ldl_solve(M, b):
    """Solve ``M x = b`` for a symmetric positive definite ``M`` (nested lists) by ``L D L^T``."""
    n = len(b)
    L = [[0] * n for _ in range(n)]
    D = [0] * n
    for j in range(n):
        D[j] = M[j][j] - sum((L[j][k] * L[j][k] * D[k] for k in range(j)), 0)
        for i in range(j + 1, n):
            L[i][j] = (M[i][j] - sum((L[i][k] * L[j][k] * D[k] for k in range(j)), 0)) / D[j]
    y = [0] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), 0)
    x = [0] * n
    for i in range(n - 1, -1, -1):
        x[i] = y[i] / D[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), 0)
    return x


__all__ = ["Tree", "Body", "Inertia", "Kinematics", "compile_tree", "rnea", "crba", "coriolis_matrix",
           "aba", "ldl_solve"]
