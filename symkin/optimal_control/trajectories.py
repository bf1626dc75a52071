"""Simple joint-space trajectories, as the Robotics Toolbox's ``jtraj`` / ``trapezoidal`` make them
(``symkin traj ROBOT --from Q0 --to Q1 --quintic|--trapezoidal``), each joint on its own:

* quintic: ``q(t) = q0 + (q1 − q0) s(τ)``, ``τ = t / T``, ``s = 10 τ³ − 15 τ⁴ + 6 τ⁵`` -- rest to
  rest with zero velocity and acceleration at both ends (Spong, Hutchinson & Vidyasagar §5.5);
  peak velocity ``15/8 (q1 − q0)/T`` at ``τ = ½``;
* trapezoidal (linear segment with parabolic blends): cruise velocity ``V = 1.5 (q1 − q0)/T``
  (the Toolbox's default), so each blend lasts ``T/3`` with acceleration ``±V / (T/3)``.

Both return ``(t, q, qd, qdd)`` arrays, samples by rows; ``samples`` points from 0 to ``T``.
"""
from __future__ import annotations

import numpy as np

KINDS = ("quintic", "trapezoidal")


def quintic(q0, q1, duration: float, t):
    q0, q1, t = np.asarray(q0, float), np.asarray(q1, float), np.asarray(t, float)
    T = float(duration)
    tau = (t / T)[:, None]
    d = (q1 - q0)[None, :]
    s = 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5
    ds = (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4) / T
    dds = (60 * tau - 180 * tau ** 2 + 120 * tau ** 3) / T ** 2
    return q0[None, :] + d * s, d * ds, d * dds


def trapezoidal(q0, q1, duration: float, t):
    q0, q1, t = np.asarray(q0, float), np.asarray(q1, float), np.asarray(t, float)
    T = float(duration)
    d = (q1 - q0)[None, :]
    V = 1.5 * d / T
    tb = T / 3.0
    a = V / tb
    tt = t[:, None]
    first, last = tt <= tb, tt >= T - tb
    q = np.where(first, q0 + 0.5 * a * tt ** 2,
                 np.where(last, q1 - 0.5 * a * (T - tt) ** 2, q0 + V * (tt - tb / 2)))
    qd = np.where(first, a * tt, np.where(last, a * (T - tt), V))
    qdd = np.where(first, a, np.where(last, -a, 0.0)) * np.ones_like(tt)
    return q, qd, qdd


def joint_trajectory(q0, q1, duration: float, kind: str = "quintic", samples: int = 101):
    """``(t, q, qd, qdd)`` of a ``kind`` trajectory (module doc) from ``q0`` to ``q1`` in ``duration`` s."""
    if kind not in KINDS:
        raise ValueError(f"trajectory kind {kind!r}: pick one of {', '.join(KINDS)}")
    if not duration > 0:
        raise ValueError("the duration must be positive")
    if samples < 2:
        raise ValueError("a trajectory needs at least 2 samples")
    t = np.linspace(0.0, float(duration), int(samples))
    q, qd, qdd = (quintic if kind == "quintic" else trapezoidal)(q0, q1, duration, t)
    return t, q, qd, qdd
