"""The robot's constants arranged for the recursive algorithms (:class:`Tree` of :class:`Body` s),
and the joint transforms and body velocities of one state (:class:`Kinematics`).

Body ``i`` lives in the *moving joint frame* of joint ``i`` (the frame after ``pre_i`` and the
joint motion ``exp([xi_i] q_i)``, before ``post_i``), where the joint's motion subspace is the
constant twist ``S_i = xi_i`` (``[0,0,0,0,0,1]`` for a DH revolute joint). Constants are cleaned
of round-off (``cos(pi/2) = 6e-17`` becomes 0) so that CasADi's and SymPy's automatic
``0 * x = 0`` drops every structural zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..engines import NUMPY, SYMPY, Engine
from ..lie import hat
from ..model import JointType
from .spatial import Inertia, _is_sx, add6, ca, cross, dot, motion_to_child, scale6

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
