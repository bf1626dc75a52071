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

These are the textbook formulas for a given pair of link lengths. ``symkin.ik(robot, T,
method="analytic")`` solves any planar arm (and every other arm with a closed form) from its
joint axes instead: :mod:`symkin.inverse_kinematics.closed_form`.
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
