"""Recursive rigid-body algorithms: RNEA, CRBA, the Coriolis matrix, forward dynamics.

Written once against :mod:`symkin.engines` on 3-vectors (engine columns, 3 x 1) and 3 x 3
matrices, so they run with SymPy (exact), CasADi SX (the fast functions) and NumPy (floats).
CasADi's and SymPy's automatic ``0 * x = 0``, ``1 * x = x`` simplifications drop every
structural zero of a joint axis or of a constant transform, which is what makes the SX
functions small; constants are cleaned of round-off (``cos(pi/2) = 6e-17`` becomes 0) for that.

Written once for serial chains and trees: body ``i`` hangs from ``parent[i]`` and lives in the
moving joint frame of joint ``i`` (:mod:`symkin.dynamics.tree`); the spatial algebra is
:mod:`symkin.dynamics.spatial`. The backward passes walk each body's ancestors, so entries of
``M`` and ``C`` between bodies on different branches are exact zeros. Results are over the
robot's coordinates (mimic joints folded in by :meth:`Tree.project`).

The Coriolis matrix is the recursive algorithm of Echeandia and Wensing (2021, "Numerical
methods to compute the Coriolis matrix and Christoffel symbols for rigid-body systems",
Algorithm 1; Pinocchio's ``computeCoriolisMatrix`` computes the same matrix in world axes).
It equals the matrix of Christoffel symbols of ``M`` without differentiating ``M``.
"""
from __future__ import annotations


from .spatial import (Inertia, add6, col6, cross_force, cross_motion, dot6, force_to_parent, motion_matrix,
                      motion_to_child, scale6, sub6)
from ..ldl import ldl_factor, ldl_solve  # noqa: F401  (re-exported)
from .tree import Body, Kinematics, Tree, compile_tree  # noqa: F401  (re-exported)


def _state(tree, q, qd, kin):
    if kin is None or (qd is not None and kin.v is None):
        kin = Kinematics(tree, q, qd)
    return kin


def rnea(tree: Tree, q, qd=None, qdd=None, gravity=True, kin: Kinematics | None = None):
    """Inverse dynamics of the rigid bodies, ``M_rb qdd + C qd + g`` (no motor inertia or friction).

    ``qd``/``qdd`` ``None`` mean zero; ``gravity=False`` leaves ``g`` out. Returns a list (coordinates).
    """
    E = tree.E
    kin = _state(tree, q, qd, kin)
    qddb = tree.body_rates(qdd)
    zero = E.zeros(3, 1)
    a0 = (-tree.gravity if gravity else zero, zero)
    acc, forces = [], []
    for i, b in enumerate(tree.bodies):
        R, p = kin.X[i]
        a = motion_to_child(E, R, p, a0 if b.parent < 0 else acc[b.parent])
        if qddb is not None:
            a = add6(a, scale6(qddb[i], b.S))
        if qd is not None:
            vi = kin.v[i]
            a = add6(a, cross_motion(E, vi, scale6(kin.qdb[i], b.S)))
            f = b.inertia.body_force(E, a, vi)
        else:
            f = b.inertia.times(E, a)
        acc.append(a)
        forces.append(f)
    tau = [0] * tree.nb
    for i in range(tree.nb - 1, -1, -1):
        b = tree.bodies[i]
        tau[i] = dot6(E, b.S, forces[i])
        if b.parent >= 0:
            R, p = kin.X[i]
            forces[b.parent] = add6(forces[b.parent], force_to_parent(E, R, p, forces[i]))
    return tree.project(tau)


def crba(tree: Tree, q, kin: Kinematics | None = None):
    """The rigid-body mass matrix (nested lists, symmetric, coordinates) by composite rigid bodies."""
    E = tree.E
    kin = kin or Kinematics(tree, q)
    nb = tree.nb
    M = [[0] * nb for _ in range(nb)]
    IC = [b.inertia for b in tree.bodies]
    for j in range(nb - 1, -1, -1):
        bj = tree.bodies[j]
        F = IC[j].times(E, bj.S)
        M[j][j] = dot6(E, bj.S, F)
        i = j
        while tree.bodies[i].parent >= 0:
            R, p = kin.X[i]
            F = force_to_parent(E, R, p, F)
            i = tree.bodies[i].parent
            M[i][j] = M[j][i] = dot6(E, tree.bodies[i].S, F)
        if bj.parent >= 0:
            R, p = kin.X[j]
            IC[bj.parent] = IC[bj.parent] + IC[j].to_parent(E, R, p)
    return tree.project_matrix(M)


def coriolis_matrix(tree: Tree, q, qd, kin: Kinematics | None = None):
    """The Coriolis matrix ``C(q, qd)``, ``C_ij = sum_k Gamma_ijk qd_k`` (Christoffel symbols of M).

    Echeandia & Wensing's Algorithm 1, with the composite ``B = (Idot + (I v) xbar*) / 2``
    carried as an inertia rate ``Idot`` and a momentum ``I v`` (ten plus six numbers per body):
    ``B S = (Idot S + S x* (I v)) / 2`` and ``B^T S = (Idot S - S x* (I v)) / 2``.
    """
    E = tree.E
    kin = _state(tree, q, qd, kin if kin is not None and kin.v is not None else None)
    half = E.half
    bodies = tree.bodies
    nb = tree.nb
    Sdot = [cross_motion(E, kin.v[i], b.S) for i, b in enumerate(bodies)]
    IC = [b.inertia for b in bodies]
    ID = [b.inertia.rate(E, kin.v[i]) for i, b in enumerate(bodies)]   # composite d/dt I
    H = [b.inertia.times(E, kin.v[i]) for i, b in enumerate(bodies)]   # composite momentum
    C = [[0] * nb for _ in range(nb)]
    for j in range(nb - 1, -1, -1):
        S = bodies[j].S
        hIdS = scale6(half, ID[j].times(E, S))
        hSxH = scale6(half, cross_force(E, S, H[j]))
        F1 = add6(add6(IC[j].times(E, Sdot[j]), hIdS), hSxH)  # IC Sdot + B S
        F2 = IC[j].times(E, S)                                # IC S
        F3 = sub6(hIdS, hSxH)                                 # B^T S
        C[j][j] = dot6(E, S, F1)
        i = j
        while bodies[i].parent >= 0:
            R, p = kin.X[i]
            F1, F2, F3 = (force_to_parent(E, R, p, F) for F in (F1, F2, F3))
            k = i = bodies[i].parent
            C[k][j] = dot6(E, bodies[k].S, F1)
            C[j][k] = dot6(E, Sdot[k], F2) + dot6(E, bodies[k].S, F3)
        p_j = bodies[j].parent
        if p_j >= 0:
            R, p = kin.X[j]
            IC[p_j] = IC[p_j] + IC[j].to_parent(E, R, p)
            ID[p_j] = ID[p_j] + ID[j].to_parent(E, R, p)
            H[p_j] = add6(H[p_j], force_to_parent(E, R, p, H[j]))
    return tree.project_matrix(C)


def aba(tree: Tree, q, qd, tau, armature=None, kin: Kinematics | None = None):
    """Forward dynamics by Featherstone's articulated-body algorithm: ``qdd`` (a list) with
    ``(M_rb + diag(armature)) qdd + C qd + g = tau`` (subtract friction from ``tau`` first).
    Chains and trees; not with mimic joints (their coupling is not a tree's: use CRBA and a solve)."""
    E = tree.E
    if tree.chain.mimic:
        raise ValueError("the articulated-body algorithm does not take mimic joints; use method 'rnea'")
    kin = _state(tree, q, qd, kin if kin is not None and kin.v is not None else None)
    bodies = tree.bodies
    nb = tree.nb
    X = [motion_matrix(E, *kin.X[i]) for i in range(nb)]
    S = [col6(E, b.S) for b in bodies]
    c = [col6(E, cross_motion(E, kin.v[i], scale6(kin.qdb[i], b.S))) for i, b in enumerate(bodies)]
    IA = [b.inertia.matrix(E) for b in bodies]
    pA = [col6(E, cross_force(E, kin.v[i], b.inertia.times(E, kin.v[i]))) for i, b in enumerate(bodies)]
    U, D, u = [None] * nb, [None] * nb, [None] * nb
    for i in range(nb - 1, -1, -1):
        U[i] = IA[i] @ S[i]
        D[i] = (S[i].T @ U[i])[0, 0] + (0 if armature is None else armature[i])
        u[i] = tau[i] - (S[i].T @ pA[i])[0, 0]
        p = bodies[i].parent
        if p >= 0:
            Ia = IA[i] - (U[i] @ U[i].T) / D[i]
            pa = pA[i] + Ia @ c[i] + U[i] * (u[i] / D[i])
            IA[p] = IA[p] + X[i].T @ Ia @ X[i]
            pA[p] = pA[p] + X[i].T @ pa
    qdd = [0] * nb
    acc = [None] * nb
    a0 = E.vstack([-tree.gravity, E.zeros(3, 1)])
    for i in range(nb):
        p = bodies[i].parent
        a = X[i] @ (a0 if p < 0 else acc[p]) + c[i]
        qdd[i] = (u[i] - (U[i].T @ a)[0, 0]) / D[i]
        acc[i] = a + S[i] * qdd[i]
    return qdd


__all__ = ["Tree", "Body", "Inertia", "Kinematics", "compile_tree", "rnea", "crba", "coriolis_matrix",
           "aba", "ldl_factor", "ldl_solve"]
