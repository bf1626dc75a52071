"""Closed-form inverse kinematics of the planar 2R and 3R arms, every branch.

Planar 2R (links ``a1``, ``a2``; Spong, Hutchinson & Vidyasagar section 5.1)::

    c2 = (x^2 + y^2 - a1^2 - a2^2) / (2 a1 a2),   q2 = atan2(+-sqrt(1 - c2^2), c2)
    q1 = atan2(y, x) - atan2(a2 sin q2, a1 + a2 cos q2)

``q2 > 0`` is the elbow-down branch (elbow to the right of the line base -> hand, with the
usual y-up drawing) and ``q2 < 0`` elbow-up. Planar 3R with the tool orientation ``phi =
q1 + q2 + q3``: the wrist point ``(x - a3 cos phi, y - a3 sin phi)`` is a 2R problem, then
``q3 = phi - q1 - q2``.

Each function returns a list of joint vectors (NumPy arrays): two branches inside the
workspace, one on its boundary (the arm stretched or folded, where both branches
coincide), none outside. Angles are wrapped to ``(-pi, pi]``.
"""
from __future__ import annotations

import math

import numpy as np

#: |c2| within this of 1 counts as the workspace boundary (one branch)
BOUNDARY_TOL = 1e-12


def _finite(name, *values):
    for v in values:
        if not math.isfinite(float(v)):
            raise ValueError(f"{name}: inputs must be finite numbers, got {values}")


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def planar_2r(a1, a2, x, y):
    """All ``[q1, q2]`` with the 2R tip at ``(x, y)``: ``[elbow_down (q2 >= 0), elbow_up (q2 < 0)]``."""
    _finite("planar_2r", a1, a2, x, y)
    a1, a2, x, y = float(a1), float(a2), float(x), float(y)
    if a1 <= 0 or a2 <= 0:
        raise ValueError(f"planar_2r: link lengths must be positive, got a1={a1}, a2={a2}")
    c2 = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
    if abs(c2) > 1 + BOUNDARY_TOL:
        return []
    c2 = min(1.0, max(-1.0, c2))
    s = math.sqrt(max(0.0, 1 - c2 * c2))
    branches = [s] if s <= math.sqrt(2 * BOUNDARY_TOL) else [s, -s]
    out = []
    for s2 in branches:
        q2 = math.atan2(s2, c2)
        q1 = math.atan2(y, x) - math.atan2(a2 * s2, a1 + a2 * c2)
        out.append(np.array([_wrap(q1), _wrap(q2)]))
    return out


def planar_3r(a1, a2, a3, x, y, phi):
    """All ``[q1, q2, q3]`` with the 3R tool at ``(x, y)`` and orientation ``phi = q1 + q2 + q3``."""
    _finite("planar_3r", a1, a2, a3, x, y, phi)
    if float(a3) < 0:
        raise ValueError(f"planar_3r: link length a3 must be non-negative, got {a3}")
    xw = float(x) - float(a3) * math.cos(phi)
    yw = float(y) - float(a3) * math.sin(phi)
    return [np.array([q1, q2, _wrap(float(phi) - q1 - q2)]) for q1, q2 in planar_2r(a1, a2, xw, yw)]


# ----------------------------------------------------------------------------
# the built-in planar arms


def _lengths(robot, names):
    values = {str(s): v for s, v in robot.parameters.items()}
    out = []
    for k in names:
        if values.get(k) is None:
            raise ValueError(f"{robot.name}: the analytic solution needs a value for parameter {k}")
        out.append(float(values[k]))
    return out


def solutions(robot, T_target):
    """Every closed-form solution for a built-in planar arm (``planar2r``, ``planar3r``).

    The target is read in the plane of the arm: ``x, y`` from the position and
    ``phi = atan2(R[1,0], R[0,0])`` (3R). For the 2R arm both branches reach the position
    and at most one also has the target's orientation; :func:`symkin.inverse_kinematics.solve` keeps the
    branches that meet its tolerance (position only, or the full pose). The robot's forward
    kinematics is checked once against the textbook arm's (a spec that is not that arm is
    rejected rather than answered wrongly). The list may be empty (outside the workspace).
    """
    T = np.asarray(T_target, dtype=float)
    if robot.n == 2:
        a1, a2 = _lengths(robot, ("a1", "a2"))
        cands = planar_2r(a1, a2, T[0, 3], T[1, 3])
    elif robot.n == 3:
        a1, a2, a3 = _lengths(robot, ("a1", "a2", "a3"))
        cands = planar_3r(a1, a2, a3, T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0]))
    else:
        raise ValueError(f"no analytic solution for {robot.name!r}: it is offered for the planar 2R and 3R arms")
    _check_planar(robot)
    return cands


def _check_planar(robot):
    """The robot's FK must be the textbook planar arm's (checked once, at three configurations)."""
    key = ("ik", "analytic_checked",)
    if robot.memo.peek(key):
        return
    fk = robot.function("fk")
    names = ("a1", "a2", "a3")[:robot.n]
    a = _lengths(robot, names)
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        T = np.array(fk(q))
        c = np.cumsum(q)
        x = sum(ai * math.cos(ci) for ai, ci in zip(a, c))
        y = sum(ai * math.sin(ci) for ai, ci in zip(a, c))
        R = np.array([[math.cos(c[-1]), -math.sin(c[-1])], [math.sin(c[-1]), math.cos(c[-1])]])
        if not (abs(T[0, 3] - x) < 1e-9 and abs(T[1, 3] - y) < 1e-9 and np.allclose(T[0:2, 0:2], R, atol=1e-9)):
            raise ValueError(f"{robot.name!r} is not the textbook planar arm (links a1..a{robot.n} along x, "
                             f"axes along z); the analytic solution does not apply")
    robot.memo[key] = True
