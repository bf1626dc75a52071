"""IK as nonlinear programs for IPOPT (CasADi ``nlpsol``), built once per robot.

Stage 1, least squares (converges from far away; an unreachable target gives the closest pose)::

    minimise_q   |p(q) - p_t|^2 + (3 - tr(R_t^T R(q))) + mu |q - q0|^2,   lower <= q <= upper

``3 - tr(R_t^T R) = 2 (1 - cos theta)`` is the smooth squared chordal distance of the
rotations (~ theta^2 near the target, no branch cut, unlike the log map); its only minimum
is ``R = R_t``. ``mu`` (default 1e-6) is a small pull toward the seed ``q0``.

Stage 2, nearest solution (tried first from the seed itself, which finds the solution
nearest a seed that is already close; and from stage 1's answer when that reached the target)::

    minimise_q   |q - q0|^2   subject to   p(q) = p_t,  vee(R_t^T R - R^T R_t) / 2 = 0,   lower <= q <= upper

so a redundant arm returns the solution nearest ``q0`` on the self-motion manifold, not
merely one near the path IPOPT took. (The rotation residual ``sin(theta) axis`` also
vanishes at ``theta = pi``; stage 2 starts at the target, and the caller checks the errors.)

Exact first and second derivatives come from CasADi. The target and the seed are NLP
parameters, so each solver is created once per robot (cached on ``robot.memo``) and reused;
the caller polishes the answer with a few damped-least-squares steps.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .compiled import symbolic_pose

IPOPT_OPTIONS = {
    "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
    # loose: the caller polishes IPOPT's answer with damped least squares to ~1e-12, and
    # a tight IPOPT tolerance only doubles the iterations (bench/bench_ik.py)
    "ipopt.tol": 1e-4, "ipopt.acceptable_tol": 1e-3, "ipopt.max_iter": 200,
    "ipopt.bound_relax_factor": 0.0,   # keep iterates within the joint limits exactly
}


def _masked(T, Rt, pt, mask):
    """With a task mask (6 bools): the masked position residuals, and the masked components of the
    world-frame rotation residual ``vee(R_t R^T - R R_t^T) / 2`` (``sin(theta) axis``)."""
    from .. import lie
    from ..engines import CASADI
    R = T[0:3, 0:3]
    dp = T[0:3, 3] - pt
    Rw = Rt @ R.T
    w = lie.vee(Rw - Rw.T, CASADI) / 2
    return [dp[i] for i in range(3) if mask[i]], [w[i] for i in range(3) if mask[3 + i]]


def nlp_solver(robot, position_only=False, mask=None):
    """Stage 1's cached ``nlpsol``; parameters ``p = [vec(R_t) (9, column-major), p_t (3), q0 (n), mu]``.
    With a ``mask``, the cost counts the masked task components only (all three rotations: the
    chordal term below; some: the squares of their residuals)."""
    key = ("ik", "nlp", bool(position_only)) + ((tuple(mask),) if mask else ())

    def compute():
        n = robot.n
        q = ca.SX.sym("q", n)
        P = ca.SX.sym("p", 13 + n)
        Rt = ca.reshape(P[0:9], 3, 3)
        pt = P[9:12]
        q0 = P[12:12 + n]
        mu = P[12 + n]
        T, _ = symbolic_pose(robot, q)
        if mask:
            pos, rot = _masked(T, Rt, pt, mask)
            f = ca.sumsqr(ca.vertcat(*pos)) + mu * ca.sumsqr(q - q0)
            f = f + ((3 - ca.trace(Rt.T @ T[0:3, 0:3])) if all(mask[3:]) else ca.sumsqr(ca.vertcat(*rot)))
        else:
            f = ca.sumsqr(T[0:3, 3] - pt) + mu * ca.sumsqr(q - q0)
        if not position_only and not mask:
            f = f + (3 - ca.trace(Rt.T @ T[0:3, 0:3]))
        return ca.nlpsol(f"{robot.name}_ik_nlp", "ipopt", {"x": q, "p": P, "f": f}, IPOPT_OPTIONS)
    return robot.memo.get(key, compute)


def nearest_solver(robot, position_only=False, mask=None):
    """Stage 2's cached ``nlpsol``; parameters ``p = [vec(R_t) (9, column-major), p_t (3), q0 (n)]``.
    With a ``mask``, the constraints are the masked task components' residuals."""
    key = ("ik", "nlp_nearest", bool(position_only)) + ((tuple(mask),) if mask else ())

    def compute():
        from .. import lie
        from ..engines import CASADI
        n = robot.n
        q = ca.SX.sym("q", n)
        P = ca.SX.sym("p", 12 + n)
        Rt = ca.reshape(P[0:9], 3, 3)
        T, _ = symbolic_pose(robot, q)
        g = T[0:3, 3] - P[9:12]
        if mask:
            pos, rot = _masked(T, Rt, P[9:12], mask)
            g = ca.vertcat(*pos, *rot)
        elif not position_only:
            Rd = Rt.T @ T[0:3, 0:3]
            g = ca.vertcat(g, lie.vee(Rd - Rd.T, CASADI) / 2)
        f = ca.sumsqr(q - P[12:12 + n])
        return ca.nlpsol(f"{robot.name}_ik_nearest", "ipopt", {"x": q, "p": P, "f": f, "g": g}, IPOPT_OPTIONS)
    return robot.memo.get(key, compute)


def _target_params(T):
    T = np.asarray(T, dtype=float)
    return np.concatenate([T[0:3, 0:3].reshape(-1, order="F"), T[0:3, 3]])


def solve_nlp(robot, T_target, q_start, q_ref, lower, upper, mu=1e-6, position_only=False, mask=None):
    """Stage 1 from ``q_start`` (pulled toward ``q_ref``): ``(q, iterations)``."""
    solver = nlp_solver(robot, position_only, mask)
    p = np.concatenate([_target_params(T_target), np.asarray(q_ref, float), [mu]])
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    sol = solver(x0=np.clip(q_start, lo, hi), p=p, lbx=lo, ubx=hi)
    q = np.clip(np.array(sol["x"], dtype=float).reshape(-1), lo, hi)
    return q, int(solver.stats().get("iter_count", 0))


def solve_nearest(robot, T_target, q_start, q_ref, lower, upper, position_only=False, mask=None):
    """Stage 2 from a solution ``q_start``: the solution nearest ``q_ref``; ``(q, iterations)``."""
    solver = nearest_solver(robot, position_only, mask)
    p = np.concatenate([_target_params(T_target), np.asarray(q_ref, float)])
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    sol = solver(x0=np.clip(q_start, lo, hi), p=p, lbx=lo, ubx=hi, lbg=0, ubg=0)
    q = np.clip(np.array(sol["x"], dtype=float).reshape(-1), lo, hi)
    return q, int(solver.stats().get("iter_count", 0))
