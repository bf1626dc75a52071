"""Joints of several degrees of freedom: their configuration spaces (Lie groups) and motion subspaces.

Pinocchio's conventions throughout (docs/conventions.md puts them side by side with MuJoCo's):

=============  ====  ====  ==============================================  ==========================
joint          nq    nv    configuration ``q``                              velocity ``v``
=============  ====  ====  ==============================================  ==========================
free-flyer     7     6     ``[x, y, z, qx, qy, qz, qw]`` (unit quaternion)  ``[v; w]`` in the body frame
spherical      4     3     ``[qx, qy, qz, qw]``                             ``w`` in the body frame
planar         4     3     ``[x, y, cos t, sin t]``                         ``[vx, vy, wz]`` in the body frame
=============  ====  ====  ==============================================  ==========================

Each joint's motion subspace ``S`` (6 x nv, linear rows first) is constant in the frame the joint
moves (its *child* frame), so the body velocity is ``v_child = X v_parent + S v_joint`` and the joint
adds no bias acceleration of its own (``S_dot = 0`` there). ``integrate(q, v) = q (+) v`` is the
group's right action ``T(q) exp(v)`` (SE(3), SO(3), SE(2)); ``difference(q0, q1) = log(T(q0)^-1 T(q1))``
its inverse; :func:`tangent_map` is ``d (q (+) dv) / d dv`` at ``dv = 0``, the ``nq x nv`` matrix
that turns a derivative in ``q`` into one in the tangent space (Pinocchio's derivatives are taken
there). Every function takes an engine ``E`` (SymPy, CasADi, NumPy floats) and plain lists.
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from . import lie
from .model import JOINT_DIMENSIONS, JointType, configuration_bounds  # noqa: F401 (configuration_bounds: public here)

__all__ = ["dimensions", "motion_subspace", "placement", "integrate", "difference", "tangent_map", "neutral",
           "random_configuration", "configuration_bounds", "sampling_box", "quaternion_multiply",
           "quaternion_exp", "quaternion_matrix"]


def sampling_box(lower, upper):
    """Finite intervals to draw configurations from (IK restarts, the model checks' states): the limits,
    or a 2 pi wide interval where one is infinite."""
    a = np.where(np.isfinite(lower), lower, np.where(np.isfinite(upper), upper - 2 * np.pi, -np.pi))
    b = np.where(np.isfinite(upper), upper, a + 2 * np.pi)
    return a, b


def dimensions(kind: JointType) -> tuple[int, int]:
    """``(nq, nv)``."""
    return JOINT_DIMENSIONS.get(kind, (1, 1))


def motion_subspace(kind: JointType) -> list:
    """The columns of ``S`` (6 x 1 SymPy twists ``[v; w]`` in the child frame), ``nv`` of them."""
    e = [sp.Matrix([1 if r == k else 0 for r in range(6)]) for k in range(6)]
    if kind is JointType.FREE:
        return e
    if kind is JointType.SPHERICAL:
        return e[3:6]
    if kind is JointType.PLANAR:
        return [e[0], e[1], e[5]]
    raise ValueError(f"{kind}: not a multi-DoF joint")


def quaternion_matrix(E, x, y, z, w):
    """The rotation of a unit quaternion given ``x, y, z, w`` (the formula Eigen and Pinocchio use)."""
    return lie.quaternion_to_matrix(E.column([w, x, y, z]), E)


def placement(E, kind: JointType, qs):
    """``(R, p)`` of the joint's motion from its ``nq`` configuration entries ``qs``."""
    if kind is JointType.FREE:
        return quaternion_matrix(E, *qs[3:7]), E.column(list(qs[0:3]))
    if kind is JointType.SPHERICAL:
        return quaternion_matrix(E, *qs[0:4]), E.zeros(3, 1)
    if kind is JointType.PLANAR:
        x, y, c, s = qs
        return E.matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]]), E.column([x, y, 0])
    raise ValueError(f"{kind}: not a multi-DoF joint")


# ---------------------------------------------------------------------------- quaternions [x, y, z, w]


def quaternion_multiply(a, b):
    """``a b`` of quaternions ``[x, y, z, w]`` (lists)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + bw * ax + ay * bz - az * by,
            aw * by + bw * ay + az * bx - ax * bz,
            aw * bz + bw * az + ax * by - ay * bx,
            aw * bw - ax * bx - ay * by - az * bz]


def quaternion_exp(E, w):
    """The unit quaternion ``[x, y, z, w]`` of the rotation ``exp([w])`` (smooth through ``w = 0``)."""
    th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    th = E.sqrt(th2)
    small = lambda: th < 1e-6      # noqa: E731
    ts = lie._guard(E, small, th)
    k = E.select([(small, lambda: E.half - th2 / 48)], lambda: E.sin(ts / 2) / ts)
    c = E.select([(small, lambda: 1 - th2 / 8)], lambda: E.cos(ts / 2))
    return [k * w[0], k * w[1], k * w[2], c]


def _quat_log(E, qt):
    """The rotation vector of a quaternion (through its matrix, :func:`symkin.lie.log_so3`)."""
    w = lie.log_so3(quaternion_matrix(E, *qt), E)
    return [w[0, 0], w[1, 0], w[2, 0]]


# ---------------------------------------------------------------------------- the group operations


def integrate(E, kind: JointType, qs, vs) -> list:
    """``q (+) v``: the configuration reached by moving with the constant body velocity ``v`` for unit time."""
    qs, vs = list(qs), list(vs)
    if kind is JointType.FREE:
        T = lie.exp_se3(E.column(vs), E)
        R0 = quaternion_matrix(E, *qs[3:7])
        p = E.column(qs[0:3]) + R0 @ T[0:3, 3:4]
        return [p[0, 0], p[1, 0], p[2, 0]] + quaternion_multiply(qs[3:7], quaternion_exp(E, vs[3:6]))
    if kind is JointType.SPHERICAL:
        return quaternion_multiply(qs, quaternion_exp(E, vs))
    if kind is JointType.PLANAR:
        x, y, c, s = qs
        vx, vy, om = vs
        so, co = E.sin(om), E.cos(om)
        small = lambda: E.fabs(om) < 1e-6    # noqa: E731
        og = lie._guard(E, small, om)
        a = E.select([(small, lambda: 1 - om * om / 6)], lambda: E.sin(og) / og)            # sin w / w
        b = E.select([(small, lambda: om / 2 - om ** 3 / 24)], lambda: (1 - E.cos(og)) / og)  # (1 - cos w) / w
        tx, ty = a * vx - b * vy, b * vx + a * vy
        return [x + c * tx - s * ty, y + s * tx + c * ty, c * co - s * so, s * co + c * so]
    raise ValueError(f"{kind}: not a multi-DoF joint")


def difference(E, kind: JointType, q0, q1) -> list:
    """``log(T(q0)^-1 T(q1))``: the body velocity that :func:`integrate` turns ``q0`` into ``q1`` with."""
    q0, q1 = list(q0), list(q1)
    if kind is JointType.FREE:
        R0, p0 = placement(E, kind, q0)
        R1, p1 = placement(E, kind, q1)
        V = lie.log_se3(lie.transform(R0.T @ R1, R0.T @ (p1 - p0), E), E)
        return [V[k, 0] for k in range(6)]
    if kind is JointType.SPHERICAL:
        R = quaternion_matrix(E, *q0).T @ quaternion_matrix(E, *q1)
        w = lie.log_so3(R, E)
        return [w[0, 0], w[1, 0], w[2, 0]]
    if kind is JointType.PLANAR:
        x0, y0, c0, s0 = q0
        x1, y1, c1, s1 = q1
        c, s = c0 * c1 + s0 * s1, c0 * s1 - s0 * c1
        t = E.atan2(s, c)
        dx, dy = x1 - x0, y1 - y0
        px, py = c0 * dx + s0 * dy, -s0 * dx + c0 * dy
        small = lambda: E.fabs(t) < 1e-4     # noqa: E731
        tg = lie._guard(E, small, t)
        alpha = E.select([(small, lambda: 1 - t * t / 12 - t ** 4 / 720)],
                         lambda: tg * E.sin(tg) / (2 * (1 - E.cos(tg))))
        return [alpha * px + t / 2 * py, alpha * py - t / 2 * px, t]
    raise ValueError(f"{kind}: not a multi-DoF joint")


def tangent_map(E, kind: JointType, qs):
    """``d (q (+) dv) / d dv`` at ``dv = 0``: ``nq x nv`` (nested lists)."""
    qs = list(qs)

    def quat_block(x, y, z, w):          # d(q * [dw/2, 1]) / d dw
        return [[w / 2, -z / 2, y / 2], [z / 2, w / 2, -x / 2], [-y / 2, x / 2, w / 2], [-x / 2, -y / 2, -z / 2]]
    if kind is JointType.FREE:
        R = quaternion_matrix(E, *qs[3:7])
        top = [[R[r, 0], R[r, 1], R[r, 2], 0, 0, 0] for r in range(3)]
        return top + [[0, 0, 0] + row for row in quat_block(*qs[3:7])]
    if kind is JointType.SPHERICAL:
        return quat_block(*qs)
    if kind is JointType.PLANAR:
        _, _, c, s = qs
        return [[c, -s, 0], [s, c, 0], [0, 0, -s], [0, 0, c]]
    raise ValueError(f"{kind}: not a multi-DoF joint")


# ---------------------------------------------------------------------------- numbers


def neutral(kind: JointType) -> list[float]:
    """The identity of the group: ``[0, 0, 0, 0, 0, 0, 1]``, ``[0, 0, 0, 1]``, ``[0, 0, 1, 0]``."""
    return {JointType.FREE: [0.0] * 6 + [1.0], JointType.SPHERICAL: [0.0, 0.0, 0.0, 1.0],
            JointType.PLANAR: [0.0, 0.0, 1.0, 0.0]}[kind]


def random_configuration(kind: JointType, rng: np.random.Generator, box: float = 1.0) -> list[float]:
    """A random configuration: positions uniform in ``[-box, box]``, a uniform random rotation."""
    if kind is JointType.PLANAR:
        t = rng.uniform(-math.pi, math.pi)
        return [float(x) for x in rng.uniform(-box, box, 2)] + [math.cos(t), math.sin(t)]
    quat = rng.normal(size=4)
    quat = list(quat / np.linalg.norm(quat))
    if kind is JointType.SPHERICAL:
        return [float(x) for x in quat]
    return [float(x) for x in rng.uniform(-box, box, 3)] + [float(x) for x in quat]


#: what a configuration entry of each joint is (for labels: ``base_x``, ``base_qw``, ...)
Q_LABELS = {JointType.FREE: ("x", "y", "z", "qx", "qy", "qz", "qw"), JointType.SPHERICAL: ("qx", "qy", "qz", "qw"),
            JointType.PLANAR: ("x", "y", "cos", "sin")}
V_LABELS = {JointType.FREE: ("vx", "vy", "vz", "wx", "wy", "wz"), JointType.SPHERICAL: ("wx", "wy", "wz"),
            JointType.PLANAR: ("vx", "vy", "wz")}


def unit_parts(kind: JointType) -> list[tuple[int, int]]:
    """The ``(start, stop)`` slices of the configuration that must be unit vectors."""
    return {JointType.FREE: [(3, 7)], JointType.SPHERICAL: [(0, 4)], JointType.PLANAR: [(2, 4)]}[kind]
