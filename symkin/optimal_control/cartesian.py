"""A Cartesian straight line (``symkin traj ROBOT --from Q0 --to Q1 --cartesian``), as the Robotics
Toolbox's ``ctraj`` then ``ikine`` make it:

* the tool's origin moves on the segment from ``p0`` to ``p1`` (the poses ``T0 = fk(Q0)``, ``T1 =
  fk(Q1)``): ``p(t) = p0 + (p1 − p0) s(t)``, with the timing law ``s`` of a quintic or trapezoidal
  profile from 0 to 1 (:mod:`symkin.optimal_control.trajectories`);
* its orientation turns by spherical linear interpolation (slerp) about one fixed axis: ``R(t) = R0
  exp(s(t) θ [k])`` with ``θ k`` the rotation vector of ``R0ᵀ R1`` (the shortest way round);
* the joints follow by inverse kinematics at every sample (Newton's method, seeded with the previous
  sample, so the arm stays on one branch from ``Q0``), the rates by the Jacobian: ``q̇ = J⁻¹ [ṗ; ω]``
  and ``q̈ = J⁻¹ ([p̈; ω̇] − J̇ q̇)``, with ``ṗ = (p1 − p0) ṡ``, ``ω = R0 k θ ṡ``, ``ω̇ = R0 k θ s̈``.

An arm that moves in fewer than six task components (the planar arms) follows the line in those it
has (``robot.task_rows()``: x, y for the 2R, x, y and the turn about z for the 3R). The task Jacobian
must be square (as many joints as those components: a redundant arm has no unique joint path) and
stay away from singular configurations along the line; the line ends at a solution of ``fk(Q1)`` on
the branch it started on (``Q1`` itself, or another elbow or wrist configuration of the same pose).
"""
from __future__ import annotations

import numpy as np

from .trajectories import KINDS, quintic, trapezoidal

#: the largest condition number of the task Jacobian along the line (beyond: a singular configuration)
MAX_CONDITION = 1e8
#: inverse kinematics at each sample: the pose errors reached [m, rad]
IK_TOLERANCE = 1e-12


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotation_vector(R):
    """``θ k`` with ``R = exp(θ [k])``, ``0 ≤ θ ≤ π``."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    theta = float(np.arccos(c))
    if theta < 1e-12:
        return np.zeros(3)
    if np.pi - theta < 1e-6:                       # a half turn: k from R + I (the symmetric part)
        B = (R + np.eye(3)) / 2.0
        k = B[:, int(np.argmax(np.diag(B)))]
        return theta * k / np.linalg.norm(k)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * np.sin(theta))
    return theta * w


def rotation(v):
    """``exp([v])`` (Rodrigues)."""
    theta = float(np.linalg.norm(v))
    if theta < 1e-15:
        return np.eye(3)
    K = _skew(v / theta)
    return np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * K @ K


def timing_law(kind: str, duration: float, t):
    """``(s, ṡ, s̈)`` from 0 to 1 in ``duration``: the quintic or trapezoidal profile."""
    if kind not in KINDS:
        raise ValueError(f"trajectory kind {kind!r}: pick one of {', '.join(KINDS)}")
    s, sd, sdd = (quintic if kind == "quintic" else trapezoidal)([0.0], [1.0], duration, t)
    return s[:, 0], sd[:, 0], sdd[:, 0]


class LineError(ValueError):
    """The line cannot be followed (a redundant arm, a singular configuration, IK fails)."""


def cartesian_trajectory(robot, q0, q1, duration: float, kind: str = "quintic", samples: int = 101):
    """``(t, q, qd, qdd, poses)``: the straight line from ``fk(q0)`` to ``fk(q1)`` (module doc);
    ``poses`` the tool poses the line asks for (``samples`` x 4 x 4)."""
    from .. import ik
    if not duration > 0:
        raise ValueError("the duration must be positive")
    if samples < 2:
        raise ValueError("a trajectory needs at least 2 samples")
    rows = robot.task_rows()
    if len(rows) != robot.n:
        raise LineError(f"{robot.name} has {robot.n} joints for {len(rows)} task components: a straight line "
                        f"fixes no unique joint path of a redundant arm (plan one with symkin plan)")
    mask = tuple(i in rows for i in range(6))
    fk, jac = robot.numeric("fk"), robot.numeric("jacobian")
    jdot = robot.numeric("jacobian_dot")
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    T0, T1 = np.asarray(fk(q0), float), np.asarray(fk(q1), float)
    p0, dp = T0[:3, 3], T1[:3, 3] - T0[:3, 3]
    R0 = T0[:3, :3]
    v = rotation_vector(R0.T @ T1[:3, :3])
    w_axis = R0 @ v                                       # θ k in the base frame
    t = np.linspace(0.0, float(duration), int(samples))
    s, sd, sdd = timing_law(kind, duration, t)
    q, qd, qdd = (np.zeros((len(t), robot.n)) for _ in range(3))
    poses = np.zeros((len(t), 4, 4))
    seed = q0
    for k in range(len(t)):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R0 @ rotation(s[k] * v), p0 + dp * s[k]
        poses[k] = T
        if k == 0:
            qk = q0
        else:
            res = ik(robot, T, q0=seed, method="newton", tolerance=IK_TOLERANCE, max_attempts=1,
                     backend="casadi", mask=None if all(mask) else mask)
            if not res.success:
                raise LineError(f"at t = {t[k]:.6g} s the line leaves what the arm reaches within its joint limits from "
                                f"the previous sample (inverse kinematics: position "
                                f"error {res.position_error:.2g} m, rotation error {res.rotation_error:.2g} rad)")
            qk = np.asarray(res.q, float)
            # no wrap of a turning joint: the path stays continuous
            qk = seed + np.arctan2(np.sin(qk - seed), np.cos(qk - seed)) * _revolute(robot) + \
                (qk - seed) * (1 - _revolute(robot))
        J = np.asarray(jac(qk), float)[rows]
        if np.linalg.cond(J) > MAX_CONDITION:
            raise LineError(f"the line passes a singular configuration at t = {t[k]:.6g} s "
                            f"(det J = {np.linalg.det(J):.2g})")
        xd = np.r_[dp * sd[k], w_axis * sd[k]][rows]
        xdd = np.r_[dp * sdd[k], w_axis * sdd[k]][rows]
        q[k] = qk
        qd[k] = np.linalg.solve(J, xd)
        Jd = np.asarray(jdot(qk, qd[k]), float)[rows]
        qdd[k] = np.linalg.solve(J, xdd - Jd @ qd[k])
        seed = qk
    return t, q, qd, qdd, poses


def _revolute(robot):
    from ..model import JointType
    return np.array([1.0 if j.type is JointType.REVOLUTE else 0.0 for j in robot.coordinates])
