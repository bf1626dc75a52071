"""Recursive rigid-body algorithms: RNEA, CRBA, the Coriolis matrix, forward dynamics.

Written once, on plain Python lists of engine scalars (SymPy expressions, CasADi SX
scalars or floats), so that CasADi's and SymPy's automatic ``0 * x = 0`` and ``1 * x = x``
simplifications drop every structural zero of a joint axis or a constant transform.

Conventions (the same as the rest of symkin and Pinocchio):

* spatial motion vectors ``[v; w]`` and forces ``[f; n]`` are linear first;
* body ``i`` lives in the *moving joint frame* of joint ``i`` (the frame after ``pre_i`` and
  the joint motion ``exp([xi_i] q_i)``, before ``post_i``), where the joint's motion
  subspace is the constant twist ``S_i = xi_i`` (``[0,0,0,0,0,1]`` for a DH revolute joint);
* a spatial inertia is stored as ``(m, h, Io)``: mass, first moment ``h = m c`` and the
  3x3 rotational inertia about the frame origin, i.e. the 6x6 matrix
  ``[[m 1, -[h]], [[h], Io]]``; ten numbers, and closed under the transforms below.

The Coriolis matrix is the recursive algorithm of Echeandia and Wensing (2021, "Numerical
methods to compute the Coriolis matrix and Christoffel symbols for rigid-body systems",
Algorithm 1; Pinocchio's ``computeCoriolisMatrix`` computes the same matrix in world axes):
it equals the matrix of Christoffel symbols of ``M`` without ever differentiating ``M``.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .engines import CASADI, NUMPY, SYMPY, Engine
from .model import JointType

# ----------------------------------------------------------------------------
# 3-vector and 3x3 helpers on lists


def _add(a, b):
    return [x + y for x, y in zip(a, b)]


def _sub(a, b):
    return [x - y for x, y in zip(a, b)]


def _scale(s, a):
    return [s * x for x in a]


def _dot(a, b):
    out = 0
    for x, y in zip(a, b):
        out = out + x * y
    return out


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _mv(R, x):
    return [_dot(R[i], x) for i in range(3)]


def _mtv(R, x):
    return [R[0][i] * x[0] + R[1][i] * x[1] + R[2][i] * x[2] for i in range(3)]


def _mm(A, B):
    return [[A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j] for j in range(3)] for i in range(3)]


def _madd(A, B):
    return [[A[i][j] + B[i][j] for j in range(3)] for i in range(3)]


def _sym_rot(R, S):
    """``R S R^T`` for a symmetric ``S`` (computes the upper triangle once)."""
    RS = _mm(R, S)
    out = [[0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            out[i][j] = out[j][i] = _dot(RS[i], R[j])
    return out


def _hat_hat_sym(a, b):
    """``[a][b] + [b][a]`` (symmetric) = ``a b^T + b a^T - 2 (a.b) 1``."""
    d = 2 * _dot(a, b)
    out = [[0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            v = a[i] * b[j] + b[i] * a[j]
            out[i][j] = out[j][i] = (v - d) if i == j else v
    return out


def _hat_sq(a, m):
    """``m [a][a] = m (a a^T - (a.a) 1)`` (symmetric)."""
    d = _dot(a, a)
    out = [[0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(i, 3):
            v = a[i] * a[j] - d if i == j else a[i] * a[j]
            out[i][j] = out[j][i] = m * v
    return out


# ----------------------------------------------------------------------------
# spatial algebra with (R, p) transforms; T = T_parent_child


def motion_to_child(R, p, m):
    """Motion ``[v; w]`` in parent coordinates -> child coordinates."""
    v, w = m[0:3], m[3:6]
    return _mtv(R, _sub(v, _cross(p, w))) + _mtv(R, w)


def force_to_parent(R, p, f):
    """Force ``[f; n]`` in child coordinates -> parent coordinates."""
    fp = _mv(R, f[0:3])
    return fp + _add(_mv(R, f[3:6]), _cross(p, fp))


def cross_motion(a, m):
    """``a x m`` for motion vectors: ``[w x mv + v x mw; w x mw]``."""
    v, w = a[0:3], a[3:6]
    return _add(_cross(w, m[0:3]), _cross(v, m[3:6])) + _cross(w, m[3:6])


def cross_force(a, f):
    """``a x* f`` for a motion ``a`` and a force ``f``: ``[w x f; w x n + v x f]``."""
    v, w = a[0:3], a[3:6]
    return _cross(w, f[0:3]) + _add(_cross(w, f[3:6]), _cross(v, f[0:3]))


@dataclass
class Inertia:
    """Spatial inertia ``(m, h, Io)``; see the module docstring."""
    m: object
    h: list
    Io: list

    def times(self, u):
        """The force ``I u`` of a motion ``u = [v; w]``: ``[m v + w x h; Io w + h x v]``."""
        v, w = u[0:3], u[3:6]
        return _add(_scale(self.m, v), _cross(w, self.h)) + _add(_mv(self.Io, w), _cross(self.h, v))

    def __add__(self, other):
        return Inertia(self.m + other.m, _add(self.h, other.h), _madd(self.Io, other.Io))

    def to_parent(self, R, p):
        """The same inertia in parent coordinates (``T_parent_child = (R, p)``)."""
        h = _mv(R, self.h)
        Io = _sym_rot(R, self.Io)
        hp = _hat_hat_sym(p, h)
        pp = _hat_sq(p, self.m)                      # m [p][p]
        Io = [[Io[i][j] - hp[i][j] - pp[i][j] for j in range(3)] for i in range(3)]
        return Inertia(self.m, _add(h, _scale(self.m, p)), Io)

    def rate(self, u):
        """``d/dt I = u x* I - I u x`` of an inertia moving with velocity ``u`` (again an Inertia, mass rate 0)."""
        v, w = u[0:3], u[3:6]
        h = _add(_scale(self.m, v), _cross(w, self.h))
        W = _hat(w)
        WI = _mm(W, self.Io)
        vh = _hat_hat_sym(v, self.h)
        # [w] Io - Io [w] = WI + WI^T (Io symmetric, [w]^T = -[w])
        Io = [[WI[i][j] + WI[j][i] - vh[i][j] for j in range(3)] for i in range(3)]
        return Inertia(0, h, Io)


def _hat(w):
    return [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]


# ----------------------------------------------------------------------------
# the tree (a serial chain here) in one engine


@dataclass
class Body:
    kind: JointType
    KR: list          # constant part of T_parent_joint: rotation (3x3) ...
    Kp: list          # ... and translation
    w: list           # joint twist [v; w] in the joint frame
    v: list
    S: list           # = v + w, the motion subspace (6)
    inertia: Inertia  # the link in the moving joint frame
    armature: object  # reflected motor inertia r^2 Jm
    viscous: object
    coulomb: object


@dataclass
class Tree:
    E: Engine
    bodies: list
    gravity: list     # in world coordinates

    @property
    def n(self):
        return len(self.bodies)


CLEAN_TOL = 1e-14


def _clean(x):
    """Snap float round-off of constants (cos(pi/2) = 6e-17) to exact 0 / +-1."""
    if isinstance(x, sp.Float) or (isinstance(x, sp.Basic) and x.is_Number and not x.is_Rational):
        f = float(x)
        if abs(f) < CLEAN_TOL:
            return sp.Integer(0)
        if abs(abs(f) - 1.0) < CLEAN_TOL:
            return sp.Integer(1 if f > 0 else -1)
    return x


def compile_tree(robot, E: Engine, symbols: dict | None = None, numeric: bool = False) -> Tree:
    """The robot's constants in engine ``E``, arranged for the recursive algorithms.

    Like :func:`symkin.kinematics.compile_chain`: CasADi (and ``numeric=True``) substitute the
    spec's parameter values, ``symbols`` maps the free ones to SX.
    """
    subs = robot.parameter_values if (numeric or E is not SYMPY) else {}

    def sym(x):
        x = sp.sympify(x)
        if subs:
            x = x.subs(subs)
        return _clean(x)

    def conv(x):
        x = sym(x)
        if E is SYMPY:
            return x
        if E is NUMPY:
            return float(x)
        return E.const(x, symbols)

    def convs(xs):
        return [conv(x) for x in xs]

    bodies = []
    prev_post = robot.base
    for j in robot.joints:
        K = prev_post * j.pre
        K = K.applyfunc(sym)
        KR = [convs(K[i, 0:3]) for i in range(3)]
        Kp = convs(K[0:3, 3])
        v, w = convs(j.twist[0:3, 0]), convs(j.twist[3:6, 0])
        # the link's inertial, from the link frame (after post) into the moving joint frame
        P = j.post
        Rp, pp = P[0:3, 0:3], P[0:3, 3]
        mass = j.link.mass
        c = Rp * j.link.com + pp
        Ic = Rp * j.link.inertia * Rp.T
        Io = Ic + mass * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
        inertia = Inertia(conv(mass), convs(mass * c), [convs(Io[i, :]) for i in range(3)])
        arm = conv(j.gear_ratio ** 2 * j.motor_inertia)
        bodies.append(Body(j.type, KR, Kp, w, v, v + w, inertia, arm, conv(j.viscous), conv(j.coulomb)))
        prev_post = j.post
    return Tree(E, bodies, convs(robot.gravity[0:3, 0]))


def _is_num(x, value):
    try:
        return float(x) == value
    except (TypeError, RuntimeError, ValueError):
        return False


def joint_transform(E, b: Body, qi):
    """``(R, p)`` of ``T_parent_body = K exp([xi] q)``."""
    if b.kind is JointType.PRISMATIC:
        Rj = None
        pj = _scale(qi, b.v)
    else:
        c, s = E.cos(qi), E.sin(qi)
        Rj = _rotation(b.w, c, s)
        if all(_is_num(x, 0.0) for x in b.v):
            pj = [0, 0, 0]
        else:
            # p = (1 - R)(w x v) + w (w.v) q
            wv = _cross(b.w, b.v)
            pj = _add(_sub(wv, _mv(Rj, wv)), _scale(_dot(b.w, b.v) * qi, b.w))
    if Rj is None:
        R = b.KR
    else:
        R = _mm(b.KR, Rj)
    p = _add(_mv(b.KR, pj), b.Kp)
    return R, p


def _rotation(w, c, s):
    """Rodrigues ``c 1 + s [w] + (1 - c) w w^T``, written out exactly for +-x, +-y, +-z axes."""
    for k in range(3):
        if _is_num(w[k], 1.0) or _is_num(w[k], -1.0):
            if all(_is_num(w[i], 0.0) for i in range(3) if i != k):
                sg = s if _is_num(w[k], 1.0) else -s
                R = [[0] * 3 for _ in range(3)]
                i, j = (k + 1) % 3, (k + 2) % 3
                R[k][k] = 1
                R[i][i], R[j][j] = c, c
                R[i][j], R[j][i] = -sg, sg
                return R
    W = _hat(w)
    oc = 1 - c
    return [[(c if i == j else 0) + s * W[i][j] + oc * w[i] * w[j] for j in range(3)] for i in range(3)]


class Kinematics:
    """Joint transforms, velocities and velocity-product accelerations of one state."""

    def __init__(self, tree: Tree, q, qd=None):
        E = tree.E
        self.tree = tree
        self.X = [joint_transform(E, b, q[i]) for i, b in enumerate(tree.bodies)]
        self.v = None
        if qd is not None:
            self.v = []
            vp = [0] * 6
            for i, b in enumerate(tree.bodies):
                R, p = self.X[i]
                vi = _add(motion_to_child(R, p, vp), _scale(qd[i], b.S))
                self.v.append(vi)
                vp = vi


def _zero6():
    return [0] * 6


def rnea(tree: Tree, q, qd=None, qdd=None, gravity=True, kin: Kinematics | None = None):
    """Inverse dynamics of the rigid bodies, ``M qdd + C qd + g`` (no motor inertia or friction).

    ``qd``/``qdd`` ``None`` mean zero; ``gravity=False`` leaves ``g`` out. Returns a list.
    """
    n = tree.n
    if kin is None or (qd is not None and kin.v is None):
        kin = Kinematics(tree, q, qd)
    a_prev = ([-x for x in tree.gravity] + [0, 0, 0]) if gravity else _zero6()
    forces = []
    for i, b in enumerate(tree.bodies):
        R, p = kin.X[i]
        a = motion_to_child(R, p, a_prev)
        if qdd is not None:
            a = _add(a, _scale(qdd[i], b.S))
        if qd is not None:
            vi = kin.v[i]
            a = _add(a, cross_motion(vi, _scale(qd[i], b.S)))
            f = _add(b.inertia.times(a), cross_force(vi, b.inertia.times(vi)))
        else:
            f = b.inertia.times(a)
        forces.append(f)
        a_prev = a
    tau = [0] * n
    for i in range(n - 1, -1, -1):
        tau[i] = _dot(tree.bodies[i].S, forces[i])
        if i > 0:
            R, p = kin.X[i]
            forces[i - 1] = _add(forces[i - 1], force_to_parent(R, p, forces[i]))
    return tau


def crba(tree: Tree, q, kin: Kinematics | None = None):
    """The rigid-body mass matrix (nested lists, symmetric) by composite rigid bodies."""
    n = tree.n
    kin = kin or Kinematics(tree, q)
    M = [[0] * n for _ in range(n)]
    IC = [b.inertia for b in tree.bodies]
    for j in range(n - 1, -1, -1):
        F = IC[j].times(tree.bodies[j].S)
        M[j][j] = _dot(tree.bodies[j].S, F)
        for i in range(j, 0, -1):
            R, p = kin.X[i]
            F = force_to_parent(R, p, F)
            M[i - 1][j] = M[j][i - 1] = _dot(tree.bodies[i - 1].S, F)
        if j > 0:
            R, p = kin.X[j]
            IC[j - 1] = IC[j - 1] + IC[j].to_parent(R, p)
    return M


def coriolis_matrix(tree: Tree, q, qd, kin: Kinematics | None = None):
    """The Coriolis matrix ``C(q, qd)`` with ``C_ij = sum_k Gamma_ijk qd_k`` (Christoffel symbols of M).

    Echeandia & Wensing's Algorithm 1 with the composite ``B = (Idot + (I v) xbar*) / 2``
    carried as an inertia rate and a momentum (ten plus six numbers per body).
    """
    n = tree.n
    if kin is None or kin.v is None:
        kin = Kinematics(tree, q, qd)
    bodies = tree.bodies
    Sdot = [cross_motion(kin.v[i], b.S) for i, b in enumerate(bodies)]
    IC = [b.inertia for b in bodies]
    ID = [b.inertia.rate(kin.v[i]) for i, b in enumerate(bodies)]      # composite d/dt I
    H = [b.inertia.times(kin.v[i]) for i, b in enumerate(bodies)]      # composite momentum
    C = [[0] * n for _ in range(n)]
    for j in range(n - 1, -1, -1):
        S = bodies[j].S
        half_IdS = _scale(sp.Rational(1, 2) if tree.E is SYMPY else 0.5, ID[j].times(S))
        half_SxH = _scale(sp.Rational(1, 2) if tree.E is SYMPY else 0.5, cross_force(S, H[j]))
        F1 = _add(_add(IC[j].times(Sdot[j]), half_IdS), half_SxH)   # IC Sdot + B S
        F2 = IC[j].times(S)                                        # IC S
        F3 = _sub(half_IdS, half_SxH)                              # B^T S
        C[j][j] = _dot(S, F1)
        for i in range(j, 0, -1):
            R, p = kin.X[i]
            F1, F2, F3 = (force_to_parent(R, p, F) for F in (F1, F2, F3))
            k = i - 1
            C[k][j] = _dot(bodies[k].S, F1)
            C[j][k] = _dot(Sdot[k], F2) + _dot(bodies[k].S, F3)
        if j > 0:
            R, p = kin.X[j]
            IC[j - 1] = IC[j - 1] + IC[j].to_parent(R, p)
            ID[j - 1] = ID[j - 1] + ID[j].to_parent(R, p)
            H[j - 1] = _add(H[j - 1], force_to_parent(R, p, H[j]))
    return C


def ldl_solve(M, b):
    """Solve ``M x = b`` for a symmetric positive definite ``M`` (lists) by ``L D L^T``, no pivoting."""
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


__all__ = ["Tree", "Body", "Inertia", "compile_tree", "rnea", "crba", "coriolis_matrix", "ldl_solve",
           "Kinematics", "CASADI"]
