"""IK as a nonlinear program for IPOPT (CasADi ``nlpsol``), built once per robot.

    minimise_q   |p(q) - p_t|^2 + (3 - tr(R_t^T R(q))) + mu |q - q0|^2
    subject to   lower <= q <= upper

``3 - tr(R_t^T R) = 2 (1 - cos theta)`` is the smooth squared chordal distance of the
rotations (~ theta^2 near the target, no branch cut, unlike the log map); its only minimum
is ``R = R_t``. The small ``mu`` (default 1e-6) picks, among the solutions of a redundant
arm, the one nearest the seed ``q0``, and biases the optimum by about ``mu |q - q0|`` -- the
caller polishes IPOPT's answer with a few damped-least-squares steps (mu = 0). Exact first
and second derivatives come from CasADi. The target, the seed and ``mu`` are NLP parameters,
so the solver is created once per robot (cached on ``robot._cache``) and reused.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .ik_fast import symbolic_pose

IPOPT_OPTIONS = {
    "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
    "ipopt.tol": 1e-12, "ipopt.acceptable_tol": 1e-10, "ipopt.max_iter": 200,
    "ipopt.bound_relax_factor": 0.0,   # keep iterates within the joint limits exactly
}


def nlp_solver(robot, position_only=False):
    """The cached ``nlpsol`` of ``robot``; parameters ``p = [vec(R_t) (9, column-major), p_t (3), q0 (n), mu]``."""
    key = ("ik_nlp", bool(position_only))
    if key not in robot._cache:
        n = robot.n
        q = ca.SX.sym("q", n)
        P = ca.SX.sym("p", 13 + n)
        Rt = ca.reshape(P[0:9], 3, 3)
        pt = P[9:12]
        q0 = P[12:12 + n]
        mu = P[12 + n]
        T, _ = symbolic_pose(robot, q)
        f = ca.sumsqr(T[0:3, 3] - pt) + mu * ca.sumsqr(q - q0)
        if not position_only:
            f = f + (3 - ca.trace(Rt.T @ T[0:3, 0:3]))
        robot._cache[key] = ca.nlpsol(f"{robot.name}_ik_nlp", "ipopt", {"x": q, "p": P, "f": f}, IPOPT_OPTIONS)
    return robot._cache[key]


def solve_nlp(robot, T_target, q_start, q_ref, lower, upper, mu=1e-6, position_only=False):
    """One IPOPT solve from ``q_start`` (regularised toward ``q_ref``): ``(q, iterations)``."""
    solver = nlp_solver(robot, position_only)
    T = np.asarray(T_target, dtype=float)
    p = np.concatenate([T[0:3, 0:3].reshape(-1, order="F"), T[0:3, 3], np.asarray(q_ref, float), [mu]])
    lo = np.where(np.isfinite(lower), lower, -np.inf)
    hi = np.where(np.isfinite(upper), upper, np.inf)
    sol = solver(x0=np.clip(q_start, lo, hi), p=p, lbx=lo, ubx=hi)
    q = np.clip(np.array(sol["x"], dtype=float).reshape(-1), lo, hi)
    iters = int(solver.stats().get("iter_count", 0))
    return q, iters
