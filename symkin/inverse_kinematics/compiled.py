"""The fast IK path: damped least squares (Levenberg--Marquardt) as CasADi SX.

One iteration, from ``q`` toward the target pose ``T_t`` (``T = fk(q)``, ``J_b`` the body
Jacobian, docs/conventions.md)::

    xi   = log(T^-1 T_t)                      # 6-vector [v; w], the body-frame pose error
    lam  = lam0 + 0.5 xi^T xi                 # Sugihara's damping: large far away, small near
    dq   = (J_b^T J_b + lam I)^-1 J_b^T xi    # Cholesky, written out in SX
    q'   = clamp(q + dq, lower, upper)        # joint limits by projection

The whole iteration is one SX expression graph (FK, Jacobian, log map, solve and clamp
share subexpressions), so CasADi evaluates a step with no Python in between; a
"chunk" of ``K`` iterations is the step unrolled ``K`` times into one SX Function, which is
what :func:`symkin.inverse_kinematics.solver.solve` calls. The same step is what the exported C loops over
(:mod:`symkin.codegen.ik`).

Errors reported everywhere (and used for success):

* ``position_error = |p_t - p|``  [m], the tool origin's distance to the target's;
* ``rotation_error = angle(R^T R_t)`` [rad], the geodesic distance on SO(3).
"""
from __future__ import annotations

import casadi as ca

from .. import lie
from ..engines import CASADI
from ..ldl import ldl_solve

#: default damping floor of the LM step (rad^2 scale); small enough for quadratic-like
#: convergence near a regular solution, large enough to keep steps bounded near singularities
LAMBDA0 = 1e-6
#: a step longer than this (rad, or m for prismatic joints) is scaled down to it
MAX_STEP = 0.6
#: an attempt whose error did not fall below STALL_RATIO times its value CHECK_EVERY
#: iterations earlier is abandoned for a random restart (tuned on Panda/UR5, bench/bench_ik.py)
CHECK_EVERY = 10
STALL_RATIO = 0.8
#: iterations of one attempt before a restart
ATTEMPT_ITERATIONS = 100


def check_numeric(robot):
    free = robot.free_parameters
    if free:
        names = ", ".join(str(s) for s in free)
        raise ValueError(f"inverse kinematics needs a value for every parameter; {names} "
                         f"has none (use robot.with_parameters({{'{free[0]}': ...}}))")


def symbolic_pose(robot, q):
    """``T_world_tool(q)`` and ``J_body(q)`` as SX of the SX vector ``q``."""
    check_numeric(robot)
    fk = robot.function("fk")
    jb = robot.function("jacobian", frame="body")
    return fk(q), jb(q)


def pose_errors_sx(T, T_t):
    """``(position_error, rotation_error)`` of ``T`` against ``T_t`` (SX scalars)."""
    dp = T_t[0:3, 3] - T[0:3, 3]
    Rd = T[0:3, 0:3].T @ T_t[0:3, 0:3]
    d = lie.vee(Rd - Rd.T, CASADI)
    s = ca.sqrt(ca.sumsqr(d)) / 2
    c = (Rd[0, 0] + Rd[1, 1] + Rd[2, 2] - 1) / 2
    return ca.sqrt(ca.sumsqr(dp)), ca.atan2(s, c)


def world_error_sx(T, T_t):
    """``[p_t - p; w]`` with ``R_t = exp([w]) R``: the pose error along the base Jacobian's rows
    (world axes), the components a task mask picks (:mod:`symkin.inverse_kinematics.task`)."""
    w = lie.log_so3(T_t[0:3, 0:3] @ T[0:3, 0:3].T, CASADI)
    return ca.vertcat(T_t[0:3, 3] - T[0:3, 3], w)


def masked_errors_sx(T, T_t, mask):
    """``(position_error, rotation_error)`` of the components in ``mask`` (6 bools): the norm of the
    masked position components; the rotation angle when rx, ry, rz are all masked, else the norm of
    the masked components of ``w`` (0 when none is)."""
    e = world_error_sx(T, T_t)
    pos = [i for i in range(3) if mask[i]]
    rot = [i for i in range(3, 6) if mask[i]]
    pe = ca.norm_2(e[pos]) if pos else ca.SX(0)
    if len(rot) == 3:
        re = pose_errors_sx(T, T_t)[1]
    else:
        re = ca.norm_2(e[rot]) if rot else ca.SX(0)
    return pe, re


def weighted_errors_sx(T, T_t, weights):
    """:func:`masked_errors_sx` with the mask an SX 6-vector of 0/1 weights."""
    e = weights * world_error_sx(T, T_t)
    angle = pose_errors_sx(T, T_t)[1]
    all_rotations = weights[3] * weights[4] * weights[5]
    return ca.norm_2(e[0:3]), ca.if_else(all_rotations > 0.5, angle, ca.norm_2(e[3:6]))


def spd_solve(A, b):
    """``A^-1 b`` for a symmetric positive definite SX matrix (an unrolled ``L D L^T``)."""
    n = A.shape[0]
    x = ldl_solve([[A[i, j] for j in range(n)] for i in range(n)], [b[i] for i in range(n)])
    return ca.vertcat(*x)


def dls_step_sx(robot, q, T_t, lower, upper, lam0=None, position_only=False, max_step=None, fixed=None,
                mask=None, weights=None):
    """One damped-least-squares step as SX: ``(q_next, position_error, rotation_error)`` at ``q``.

    ``fixed`` (SX n-vector of 0/1, optional): joints held where they are (their Jacobian columns
    are zeroed), so the others solve for the whole error -- the step of an active set of joints
    that sit at a limit the plain step pushes them past (:mod:`symkin.codegen.ik`'s loop).
    ``mask`` (6 bools, optional): solve for those task components only (world-frame errors
    :func:`world_error_sx` and the base Jacobian's rows); the errors are :func:`masked_errors_sx`.
    ``weights`` (SX 6-vector of 0/1, optional): the same with the mask an input (the exported C's
    ``NAME_ik_masked``): the rows are multiplied by the weights instead of selected.
    """
    lam0 = LAMBDA0 if lam0 is None else lam0
    max_step = MAX_STEP if max_step is None else max_step
    T, J = symbolic_pose(robot, q)
    n = robot.n
    perr, rerr = pose_errors_sx(T, T_t)
    if weights is not None:
        R = T[0:3, 0:3]
        e = weights * world_error_sx(T, T_t)
        J = ca.diag(weights) @ ca.vertcat(R @ J[0:3, :], R @ J[3:6, :])
        perr, rerr = weighted_errors_sx(T, T_t, weights)
    elif mask is not None and not position_only:
        rows = [i for i in range(6) if mask[i]]
        R = T[0:3, 0:3]
        e = world_error_sx(T, T_t)[rows]
        J = ca.vertcat(R @ J[0:3, :], R @ J[3:6, :])[rows, :]
        perr, rerr = masked_errors_sx(T, T_t, mask)
    elif position_only:
        # world-frame position error with the base Jacobian's linear rows: J_v = R J_b[v]
        e = T_t[0:3, 3] - T[0:3, 3]
        J = T[0:3, 0:3] @ J[0:3, :]
    else:
        e = lie.log_se3(lie.se3_inverse(T, CASADI) @ T_t, CASADI)
    if fixed is not None:
        J = J @ ca.diag(1 - fixed)
    lam = lam0 + 0.5 * ca.sumsqr(e)
    m = J.shape[0]
    if n <= m:
        dq = spd_solve(J.T @ J + lam * ca.SX.eye(n), J.T @ e)
    else:
        dq = J.T @ spd_solve(J @ J.T + lam * ca.SX.eye(m), e)
    norm = ca.sqrt(ca.sumsqr(dq))
    dq = dq * ca.fmin(1.0, max_step / ca.fmax(norm, 1e-300))
    q_next = ca.fmin(ca.fmax(q + dq, lower), upper)
    return q_next, perr, rerr


def step_function(robot, position_only=False, lam0=None, name=None, fixed=False, row_major=False, mask=None,
                  weighted=False):
    """``step(q, T_target, lower, upper) -> (q_next, err)``; ``err = [position, rotation]`` at ``q``.

    ``fixed=True`` adds a fifth input, ``fixed`` (n values, 1 = hold that joint; see
    :func:`dls_step_sx`). ``row_major=True`` takes ``T_target`` as 16 numbers row by row (the
    generated C's layout) instead of CasADi's column-major 4x4. ``weighted=True`` adds the input
    ``weights`` (6 values 0/1: the task mask, :func:`dls_step_sx`).
    """
    n = robot.n
    q = ca.SX.sym("q", n)
    T_in = ca.SX.sym("T_target", 16) if row_major else ca.SX.sym("T_target", 4, 4)
    T_t = ca.reshape(T_in, 4, 4).T if row_major else T_in
    lo = ca.SX.sym("lower", n)
    hi = ca.SX.sym("upper", n)
    hold = ca.SX.sym("fixed", n) if fixed else None
    wts = ca.SX.sym("weights", 6) if weighted else None
    q_next, perr, rerr = dls_step_sx(robot, q, T_t, lo, hi, lam0=lam0, position_only=position_only, fixed=hold,
                                     mask=mask, weights=wts)
    # FK and the Jacobian were expanded separately: merge their common subexpressions (~15 % fewer ops)
    out = ca.cse(ca.vertcat(q_next, perr, rerr))
    name = name or f"{robot.name}_ik_step"
    ins, names = [q, T_in, lo, hi], ["q", "T_target", "lower", "upper"]
    if fixed:
        ins, names = ins + [hold], names + ["fixed"]
    if weighted:
        ins, names = ins + [wts], names + ["weights"]
    return ca.Function(name, ins, [out[0:n], out[n:n + 2]], names, ["q_next", "err"])


def chunk_function(robot, iterations, position_only=False, lam0=None, mask=None):
    """``chunk(q, T_target, lower, upper) -> (q_K, err_K)``: ``iterations`` DLS steps in one SX Function.

    ``err_K = [position_error, rotation_error]`` at the returned ``q_K`` (of the ``mask``'s
    components with a mask). Cached on the robot.
    """
    lam0 = LAMBDA0 if lam0 is None else lam0
    mask = None if mask is None else tuple(bool(m) for m in mask)
    key = ("ik", "chunk", int(iterations), bool(position_only), float(lam0), MAX_STEP) + ((mask,) if mask else ())

    def compute():
        step = step_function(robot, position_only, lam0, mask=mask)
        n = robot.n
        q = ca.SX.sym("q", n)
        T_t = ca.SX.sym("T_target", 4, 4)
        lo = ca.SX.sym("lower", n)
        hi = ca.SX.sym("upper", n)
        x = q
        for _ in range(int(iterations)):
            x, _err = step(x, T_t, lo, hi)
        T, _ = symbolic_pose(robot, x)
        perr, rerr = pose_errors_sx(T, T_t) if mask is None else masked_errors_sx(T, T_t, mask)
        return ca.Function(f"{robot.name}_ik_chunk{iterations}", [q, T_t, lo, hi],
                           [x, ca.vertcat(perr, rerr)], ["q0", "T_target", "lower", "upper"], ["q", "err"])
    return robot.memo.get(key, compute)


def errors_function(robot, mask=None):
    """``err(q, T_target) -> [position_error, rotation_error]`` (of the ``mask``'s components with a
    mask; cached)."""
    mask = None if mask is None else tuple(bool(m) for m in mask)
    key = ("ik", "errors",) + ((mask,) if mask else ())

    def compute():
        q = ca.SX.sym("q", robot.n)
        T_t = ca.SX.sym("T_target", 4, 4)
        T, _ = symbolic_pose(robot, q)
        perr, rerr = pose_errors_sx(T, T_t) if mask is None else masked_errors_sx(T, T_t, mask)
        return ca.Function(f"{robot.name}_ik_errors", [q, T_t], [ca.vertcat(perr, rerr)],
                           ["q", "T_target"], ["err"])
    return robot.memo.get(key, compute)


__all__ = ["LAMBDA0", "MAX_STEP", "CHECK_EVERY", "STALL_RATIO", "ATTEMPT_ITERATIONS", "step_function",
           "chunk_function", "errors_function", "pose_errors_sx", "spd_solve", "dls_step_sx", "world_error_sx",
           "masked_errors_sx"]
