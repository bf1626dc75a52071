"""The spherical wrist: the last three joint axes meeting in one point, the wrist centre."""
from __future__ import annotations

import numpy as np

from ..model import JointType


def spherical_wrist(robot, samples: int = 4, seed: int = 0, tol: float = 1e-9):
    """``(k, m)`` when the axes of the last three joints (revolute) meet in one point at every
    configuration: ``k`` the 0-based index of the first wrist joint, ``m`` the first frame (1-based,
    frames ``1..n`` of the links) whose origin is that point, the wrist centre; ``None`` otherwise
    (also when a parameter has no value: the check is numeric, at seeded random configurations).
    """
    n = robot.n
    if n < 3 or robot.free_parameters or any(j.type is not JointType.REVOLUTE for j in robot.joints[-3:]):
        return None
    frames, Js = robot.numeric("frames"), robot.numeric("jacobian", frame="space")
    rng = np.random.default_rng(seed)
    candidates = None
    for _ in range(samples):
        q = rng.uniform(-2.0, 2.0, n)
        J = np.asarray(Js(q))
        rows, rhs = [], []
        for i in range(n - 3, n):
            w, v = J[3:, i], J[:3, i]
            p = np.cross(w, v)                     # a point on the axis
            P = np.eye(3) - np.outer(w, w)         # distance to the line: |P (x - p)|
            rows.append(P)
            rhs.append(P @ p)
        A, b = np.vstack(rows), np.concatenate(rhs)
        c, *_ = np.linalg.lstsq(A, b, rcond=None)
        if np.max(np.abs(A @ c - b)) > tol * max(1.0, np.max(np.abs(b))):
            return None
        F = np.asarray(frames(q))
        origins = [F[:3, 4 * k + 3] for k in range(n)]
        hits = {k + 1 for k, o in enumerate(origins) if np.max(np.abs(o - c)) <= tol * max(1.0, np.max(np.abs(c)))}
        candidates = hits if candidates is None else candidates & hits
        if not candidates:
            return None
    return n - 3, min(candidates)
