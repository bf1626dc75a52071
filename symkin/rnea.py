"""Recursive rigid-body algorithms: RNEA, CRBA, the Coriolis matrix, forward dynamics.

Written once against :mod:`symkin.engines` on 3-vectors (engine columns, 3 x 1) and 3 x 3
matrices, so they run with SymPy (exact), CasADi SX (the fast functions) and NumPy (floats).
CasADi's and SymPy's automatic ``0 * x = 0``, ``1 * x = x`` simplifications drop every
structural zero of a joint axis or of a constant transform, which is what makes the SX
functions small; constants are cleaned of round-off (``cos(pi/2) = 6e-17`` becomes 0) for that.

Conventions (the same as the rest of symkin and Pinocchio):

* spatial motion vectors ``[v; w]`` and forces ``[f; n]`` are linear first, stored as pairs
  ``(lin, ang)`` of 3-vectors;
* body ``i`` lives in the *moving joint frame* of joint ``i`` (the frame after ``pre_i`` and
  the joint motion ``exp([xi_i] q_i)``, before ``post_i``), where the joint's motion
  subspace is the constant twist ``S_i = xi_i`` (``[0,0,0,0,0,1]`` for a DH revolute joint);
* a spatial inertia is ``(m, h, Io)``: mass, first moment ``h = m c`` and the 3x3 rotational
  inertia about the frame origin, i.e. the 6x6 matrix ``[[m 1, -[h]], [[h], Io]]``; ten
  numbers, and closed under change of frame and under time differentiation.

The Coriolis matrix is the recursive algorithm of Echeandia and Wensing (2021, "Numerical
methods to compute the Coriolis matrix and Christoffel symbols for rigid-body systems",
Algorithm 1; Pinocchio's ``computeCoriolisMatrix`` computes the same matrix in world axes).
It equals the matrix of Christoffel symbols of ``M`` without differentiating ``M``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .engines import NUMPY, SYMPY, Engine
from .lie import hat
from .model import JointType

try:
    import casadi as ca
except ImportError:  # pragma: no cover
    ca = None

# ----------------------------------------------------------------------------
# 3-vector helpers that dispatch on the engine of their arguments


def _is_sx(x):
    return ca is not None and isinstance(x, ca.SX)


def cross(a, b):
    if _is_sx(a) or _is_sx(b):
        return ca.cross(a, b)
    if isinstance(a, sp.MatrixBase):
        return a.cross(b)
    return np.cross(a, b, axis=0)


def dot(a, b):
    if _is_sx(a) or _is_sx(b):
        return ca.dot(a, b)
    if isinstance(a, sp.MatrixBase):
        return a.dot(b)
    return float((a.T @ b)[0, 0])


def _outer_sym(a, b):
    """``a b^T + b a^T``."""
    ab = a @ b.T
    return ab + ab.T


def _sym_rot(R, S):
    """``R S R^T`` for a symmetric ``S``."""
    return R @ S @ R.T


# ----------------------------------------------------------------------------
# spatial algebra; a transform is (R, p) with T = T_parent_child


def motion_to_child(R, p, m):
    """Motion ``(v, w)`` in parent coordinates -> child coordinates."""
    v, w = m
    return R.T @ (v - cross(p, w)), R.T @ w


def force_to_parent(R, p, f):
    """Force ``(f, n)`` in child coordinates -> parent coordinates."""
    fp = R @ f[0]
    return fp, R @ f[1] + cross(p, fp)


def cross_motion(a, m):
    """``a x m`` for motion vectors: ``(w x mv + v x mw, w x mw)``."""
    v, w = a
    return cross(w, m[0]) + cross(v, m[1]), cross(w, m[1])


def cross_force(a, f):
    """``a x* f`` for a motion ``a`` and a force ``f``: ``(w x f, w x n + v x f)``."""
    v, w = a
    return cross(w, f[0]), cross(w, f[1]) + cross(v, f[0])


def add6(a, b):
    return a[0] + b[0], a[1] + b[1]


def sub6(a, b):
    return a[0] - b[0], a[1] - b[1]


def scale6(s, a):
    return s * a[0], s * a[1]


def dot6(a, b):
    return dot(a[0], b[0]) + dot(a[1], b[1])


@dataclass
class Inertia:
    """Spatial inertia ``(m, h, Io)``; see the module docstring."""
    m: object
    h: object
    Io: object

    def times(self, u):
        """The force ``I u`` of a motion ``u = (v, w)``: ``(m v + w x h, Io w + h x v)``."""
        v, w = u
        return self.m * v + cross(w, self.h), self.Io @ w + cross(self.h, v)

    def body_force(self, a, v):
        """``I a + v x* (I v)``, the Newton-Euler force of a body with velocity ``v``, acceleration ``a``.

        Written with ``b = a_lin + w x v_lin`` (the classical acceleration of the frame origin):
        ``(m b + alpha x h + w x (w x h), Io alpha + h x b + w x (Io w))`` -- fewer products than
        forming ``I v`` and ``v x* (I v)``.
        """
        vl, w = v
        al, alpha = a
        b = al + cross(w, vl)
        lin = self.m * b + cross(alpha, self.h) + cross(w, cross(w, self.h))
        ang = self.Io @ alpha + cross(self.h, b) + cross(w, self.Io @ w)
        return lin, ang

    def __add__(self, other):
        return Inertia(self.m + other.m, self.h + other.h, self.Io + other.Io)

    def to_parent(self, E, R, p):
        """The same inertia in parent coordinates (``T_parent_child = (R, p)``).

        ``h' = R h + m p``, ``Io' = R Io R^T - ([p][Rh] + [Rh][p]) - m [p][p]``.
        """
        h = R @ self.h
        d = dot(p, h)
        mp = self.m * p
        # [a][b] + [b][a] = a b^T + b a^T - 2 (a.b) 1 ;  m [p][p] = (m p) p^T - m (p.p) 1
        corr = _outer_sym(p, h) + mp @ p.T - (2 * d + dot(mp, p)) * E.eye(3)
        return Inertia(self.m, h + mp, _sym_rot(R, self.Io) - corr)

    def rate(self, E, u):
        """``d/dt I = u x* I - I (u x)`` of an inertia moving with velocity ``u`` (mass rate 0).

        ``h' = m v + w x h``, ``Io' = [w] Io - Io [w] - ([v][h] + [h][v])``.
        """
        v, w = u
        WI = hat(w, E) @ self.Io
        Io = WI + WI.T - (_outer_sym(v, self.h) - 2 * dot(v, self.h) * E.eye(3))
        return Inertia(0, self.m * v + cross(w, self.h), Io)


# ----------------------------------------------------------------------------
# the tree (a serial chain here) in one engine


@dataclass
class Body:
    kind: JointType
    KR: object        # constant part of T_parent_joint: rotation (3x3) ...
    Kp: object        # ... and translation (3x1)
    v: object         # joint twist (v, w) in the joint frame
    w: object
    inertia: Inertia  # the link in the moving joint frame
    armature: object  # reflected motor inertia r^2 Jm
    viscous: object
    coulomb: object
    axis: int | None  # k when w = +-e_k (a coordinate axis), else None
    axis_sign: int
    v_zero: bool

    @property
    def S(self):
        return self.v, self.w


@dataclass
class Tree:
    E: Engine
    bodies: list
    gravity: object   # 3x1, world coordinates

    @property
    def n(self):
        return len(self.bodies)


CLEAN_TOL = 1e-14


def _snap(f: float) -> float:
    if abs(f) < CLEAN_TOL:
        return 0.0
    if abs(abs(f) - 1.0) < CLEAN_TOL:
        return 1.0 if f > 0 else -1.0
    return f


def _scalar_value(x):
    """The float value of a constant engine scalar, else None."""
    if _is_sx(x):
        return float(x) if x.is_constant() else None
    if isinstance(x, sp.Basic):
        return float(x) if x.is_number else None
    return float(x)


def clean(E, m):
    """Snap float round-off of constants (``cos(pi/2) = 6e-17``) to exact 0 and +-1.

    Exact zeros let the ``0 * x = 0`` simplification drop terms; the change is below 1e-14.
    """
    if E is NUMPY:
        if np.isscalar(m):
            return _snap(float(m))
        return np.vectorize(_snap, otypes=[float])(np.asarray(m, dtype=float))
    if E is SYMPY:
        def f(e):
            if isinstance(e, sp.Float):
                v = _snap(float(e))
                return sp.Integer(int(v)) if v in (0.0, 1.0, -1.0) else e
            return e
        return m.applyfunc(f) if isinstance(m, sp.MatrixBase) else f(m)
    m = ca.SX(m)
    if m.is_constant():           # the usual case: one conversion instead of a loop over entries
        return ca.SX(clean(NUMPY, np.array(ca.DM(m))))
    out = ca.SX(m)
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            if m[i, j].is_constant():
                out[i, j] = _snap(float(m[i, j]))
    return out


def compile_tree(chain) -> Tree:
    """The constants of a :class:`symkin.kinematics.Chain` arranged for the recursive algorithms.

    ``K_i = post_{i-1} pre_i`` (``post_{-1} = base``) and the link inertials moved from the link
    frame into the moving joint frame, all in the chain's engine.
    """
    E = chain.E
    bodies = []
    prev_post = chain.base
    for i in range(chain.n):
        K = clean(E, prev_post @ chain.pre[i])
        tw = clean(E, chain.twist[i])
        v, w = tw[0:3, 0:1], tw[3:6, 0:1]
        nums = [_scalar_value(w[k, 0]) for k in range(3)]
        axis, sign = None, 1
        if all(x is not None for x in nums):
            nz = [k for k in range(3) if nums[k] != 0.0]
            if len(nz) == 1 and abs(nums[nz[0]]) == 1.0:
                axis, sign = nz[0], (1 if nums[nz[0]] > 0 else -1)
        v_zero = all(_scalar_value(v[k, 0]) == 0.0 for k in range(3))
        # the link's inertial, from the link frame (after post) into the moving joint frame
        P = chain.post[i]
        Rp, pp = P[0:3, 0:3], P[0:3, 3:4]
        link = chain.links[i]
        mass = link.mass
        c = Rp @ link.com + pp
        Ic = Rp @ link.inertia @ Rp.T
        Io = Ic + mass * (dot(c, c) * E.eye(3) - c @ c.T)
        inertia = Inertia(mass, clean(E, mass * c), clean(E, Io))
        arm = chain.gear_ratio[i] ** 2 * chain.motor_inertia[i]
        bodies.append(Body(chain.types[i], K[0:3, 0:3], K[0:3, 3:4], v, w, inertia, arm,
                           chain.viscous[i], chain.coulomb[i], axis, sign, v_zero))
        prev_post = P
    return Tree(E, bodies, chain.gravity)


def _rotation(E, b: Body, c, s):
    """``exp([w] q)``: Rodrigues ``c 1 + s [w] + (1 - c) w w^T``, exact for +-x, +-y, +-z axes."""
    if b.axis is not None:
        k = b.axis
        sg = s if b.axis_sign > 0 else -s
        R = [[0] * 3 for _ in range(3)]
        i, j = (k + 1) % 3, (k + 2) % 3
        R[k][k] = 1
        R[i][i], R[j][j] = c, c
        R[i][j], R[j][i] = -sg, sg
        return E.matrix(R)
    w = b.w
    return c * E.eye(3) + s * hat(w, E) + (1 - c) * (w @ w.T)


def joint_transform(E, b: Body, qi):
    """``(R, p)`` of ``T_parent_body = K exp([xi] q)``."""
    if b.kind is JointType.PRISMATIC:
        return b.KR, b.KR @ (qi * b.v) + b.Kp
    Rj = _rotation(E, b, E.cos(qi), E.sin(qi))
    R = b.KR @ Rj
    if b.v_zero:
        return R, b.Kp
    # p = (1 - R)(w x v) + w (w.v) q
    wv = cross(b.w, b.v)
    pj = wv - Rj @ wv + (dot(b.w, b.v) * qi) * b.w
    return R, b.KR @ pj + b.Kp


def _zeros3(E):
    return E.zeros(3, 1)


class Kinematics:
    """Joint transforms and body velocities of one state (shared by the algorithms)."""

    def __init__(self, tree: Tree, q, qd=None):
        E = tree.E
        self.tree = tree
        self.X = [joint_transform(E, b, q[i]) for i, b in enumerate(tree.bodies)]
        self.v = None
        if qd is not None:
            self.v = []
            vp = None
            for i, b in enumerate(tree.bodies):
                R, p = self.X[i]
                own = scale6(qd[i], b.S)
                vi = own if vp is None else add6(motion_to_child(R, p, vp), own)
                self.v.append(vi)
                vp = vi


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
