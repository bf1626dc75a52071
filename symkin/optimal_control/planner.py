"""``plan(robot, start, goal, ...)``: a point-to-point trajectory by direct multiple shooting and IPOPT.

The transcription (``N`` intervals of length ``h = T / N``, each integrated by ``S`` steps of classical
RK4, ``dt = h / S``):

* torques ``tau_k``, ``k = 0..N-1``, held constant on interval ``k`` (zero-order hold);
* the RK4 steps are *lifted*: every stage point ``(q, qd, qdd)`` of every step is a decision variable,
  and the dynamics hold there as inverse dynamics, ``tau(q, qd, qdd) = tau_k`` (symkin's ``tau``, friction
  included unless ``friction=False``); the stage and step relations of RK4 are linear in them. At a
  solution the states are exactly classical RK4 of the forward dynamics ``qdd(q, qd, tau_k)``.
  The constraint Jacobian is built from the exported ``rnea_derivatives`` and IPOPT takes exact Newton
  steps with the Hessian of ``lambda^T tau`` at every point (:mod:`.dynamics`);
* bounds: joint limits and velocity limits on the states of the integration grid, effort limits on
  ``tau_k`` (limits the robot does not give are open);
* boundary conditions: ``x_0 = (q_start, qd_start)``; ``x_N = (q_goal, qd_goal)``, or for a goal
  pose ``fk(q_N) = T_goal`` (position and orientation) with ``qd_N = qd_goal``;
* cost: minimum torque ``h sum_k tau_k^T tau_k + w dt sum |a|^2 / 4`` (the integral of ``tau^T tau``, plus
  ``w = 1e-2`` times the mean squared stage acceleration, which makes the optimum unique where moving a
  joint costs next to no torque), or minimum time ``T + 1e-3 h sum_k |tau_k / tau_max|^2 / n`` (the small
  torque term makes the solution unique).

The initial guess is the quintic (minimum-jerk) motion between the boundary states and its
inverse-dynamics torques.
"""
from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from .dynamics import point_functions
from .trajectory import Trajectory
from ..errors import InputError
from ..limits import MAX_ANGLE, MAX_INTERVALS, MAX_ITERATIONS, MAX_PERIOD, MAX_PLAN_STEPS, MAX_SUBSTEPS

#: IPOPT statuses that count as solved
SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: weight of the torque term in the minimum-time cost
TIME_REGULARIZATION = 1e-3
#: weight of the acceleration term in the minimum-torque cost ((N m)^2 per (rad/s^2)^2): makes the optimum
#: unique where moving a joint costs next to no torque (light wrists)
ACCELERATION_WEIGHT = 1e-2
#: the RK4 stage times (fractions of a step) and weights
RK4_C = (0.0, 0.5, 0.5, 1.0)


def _limits(robot):
    n = robot.n
    vel = np.array([math.inf if j.velocity_limit is None else float(j.velocity_limit) for j in robot.coordinates])
    eff = np.array([math.inf if j.effort_limit is None else float(j.effort_limit) for j in robot.coordinates])
    lo, hi = np.array(robot.lower, dtype=float), np.array(robot.upper, dtype=float)
    assert lo.shape == (n,)
    return lo, hi, vel, eff


def _state(value, n, what):
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape != (n,):
        raise InputError(f"{what} has {v.shape[0]} values; the robot has {n} joints")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{what} contains a value that is not a finite number")
    if np.any(np.abs(v) > MAX_ANGLE):
        raise InputError(f"{what}: {np.max(np.abs(v)):g} is beyond {MAX_ANGLE:g} in magnitude (rad, m, rad/s or "
                         f"m/s; docs/cli.md, 'Bounds')")
    return v


def _within(robot, v, lo, hi, what, kind="limits"):
    for i in range(len(v)):
        if not (lo[i] <= v[i] <= hi[i]):
            raise InputError(f"{what}: joint {robot.joint_names[i]} = {v[i]:g} is outside its {kind} "
                             f"[{lo[i]:g}, {hi[i]:g}]")


def quintic(q0, qd0, q1, qd1, T, t):
    """Positions, velocities, accelerations (``(len(t), n)``) of the quintic with the given boundary
    positions and velocities and zero boundary accelerations."""
    s = np.asarray(t, dtype=float)[:, None] / T
    H = [(1, 0, 0, -10, 15, -6), (0, 1, 0, -6, 8, -3), (0, 0, 0, 10, -15, 6), (0, 0, 0, -4, 7, -3)]
    coef = [q0, T * qd0, q1, T * qd1]
    out = []
    for d in range(3):
        total = 0
        for h, c in zip(H, coef):
            poly = np.polynomial.Polynomial(h).deriv(d)
            total = total + poly(s) * c
        out.append(total / T ** d)
    return out


def default_duration(dq, vel) -> float:
    """Long enough that the quintic's peak velocity ``1.875 |dq| / T`` stays below 80 % of every
    velocity limit (1 rad/s or m/s where there is none), and at least 1 s; rounded up to 0.1 s."""
    v = np.where(np.isfinite(vel), vel, 1.0)
    T = max(1.0, float(np.max(1.875 * np.abs(dq) / (0.8 * v))))
    return math.ceil(T * 10 - 1e-9) / 10


class _Transcription:
    """The decision variables and constraints of RK4 multiple shooting with lifted stage accelerations.

    ``M = N S`` RK4 steps of ``dt``. Variables: the states ``X`` (``2n x (M + 1)``) on the integration grid,
    the stage accelerations ``A`` (``n x 4M``, stage-major: column ``i M + m`` is stage ``i`` of step ``m``),
    the torques ``U`` (``n x N``) and, for ``min_time``, ``T``. With ``k_i = (qd_i, a_i)`` the RK4 stage
    states are explicit in them::

        z0 = (q, qd)                          z1 = (q + dt/2 qd, qd + dt/2 a0)
        z2 = (q + dt/2 qd + dt^2/4 a0, qd + dt/2 a1)        z3 = (q + dt qd + dt^2/2 a1, qd + dt a2)
        x+ = (q + dt qd + dt^2/6 (a0 + a1 + a2), qd + dt/6 (a0 + 2 a1 + 2 a2 + a3))

    and the dynamics hold at every stage as inverse dynamics, ``tau(z_i, a_i) = tau_k``: then ``a_i`` is the
    forward dynamics at ``z_i`` and ``x+`` is classical RK4.
    """

    def __init__(self, tau, hess, n, N, S, min_time):
        self.tau, self.hess, self.n, self.N, self.S, self.M = tau, hess, n, N, S, N * S
        M = self.M
        self.sizes = [2 * n * (M + 1), n * 4 * M, n * N, 1 if min_time else 0]
        self.w = ca.MX.sym("w", sum(self.sizes))
        parts = ca.vertsplit(self.w, [int(x) for x in np.cumsum([0] + self.sizes)])
        self.X = ca.reshape(parts[0], 2 * n, M + 1)
        self.A = ca.reshape(parts[1], n, 4 * M)
        self.U = ca.reshape(parts[2], n, N)
        self.T = parts[3] if min_time else None
        self.n_dynamics = n * 4 * M

    @property
    def q_final(self):
        return self.X[:self.n, self.M]

    def _stages(self, dt):
        n, M = self.n, self.M
        Q, V = self.X[:n, :M], self.X[n:, :M]
        a = [self.A[:, i * M:(i + 1) * M] for i in range(4)]
        Zq = ca.horzcat(Q, Q + dt / 2 * V, Q + dt / 2 * V + dt * dt / 4 * a[0], Q + dt * V + dt * dt / 2 * a[1])
        Zv = ca.horzcat(V, V + dt / 2 * a[0], V + dt / 2 * a[1], V + dt * a[2])
        end = ca.vertcat(Q + dt * V + dt * dt / 6 * (a[0] + a[1] + a[2]), V + dt / 6 * (a[0] + 2 * a[1] + 2 * a[2] + a[3]))
        return Zq, Zv, end

    def constraints(self, h):
        """``(dynamics, continuity)``: ``tau(z, a) - tau_k`` at every stage (``n x 4M``) and ``x_m+1 - x+``."""
        n, M, S = self.n, self.M, self.S
        Zq, Zv, end = self._stages(h / S)
        Ustep = ca.reshape(ca.repmat(self.U, S, 1), n, M) if S > 1 else self.U
        tau = self.tau.map(4 * M)(Zq, Zv, self.A)
        return ca.vec(tau - ca.repmat(Ustep, 1, 4)), ca.vec(self.X[:, 1:] - end)

    def hessian(self, J, rest, h, p):
        """``hess_lag(x, p, lam_f, lam_g)`` for IPOPT (``g = [dynamics; rest]``).

        ``rest`` and the cost are differentiated by CasADi; the dynamics contribute ``Jz^T B Jz`` with
        ``B`` the block diagonal of the point Hessians of ``lam^T tau`` and ``Jz`` the (constant, for a fixed
        duration) Jacobian of the stage points ``(z, a)`` in ``w``, and, for ``min_time``, ``gbar^T d2z/dw2``
        with ``gbar = (d tau / d(z, a))^T lam`` (the stage points are bilinear in ``T`` and ``w``)."""
        n, M, nd = self.n, self.M, self.n_dynamics
        w = self.w
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nd + rest.shape[0])
        H = ca.hessian(lam_f * J + ca.dot(lam_g[nd:], rest), w)[0]
        lam = ca.reshape(lam_g[:nd], n, 4 * M)
        Zq, Zv, _ = self._stages(h / self.S)
        points = ca.vertcat(Zq, Zv, self.A)                 # 3n x 4M: (q, qd, qdd) of every stage
        blocks = self.hess.map(4 * M)(Zq, Zv, self.A, lam)
        B = ca.diagcat(*ca.horzsplit(blocks, 3 * n))
        Jz = ca.jacobian(ca.vec(points), w)
        H = H + ca.mtimes(Jz.T, ca.mtimes(B, Jz))
        if self.T is not None:
            zs, gs = ca.MX.sym("z", 3 * n, 4 * M), ca.MX.sym("gbar", 3 * n, 4 * M)
            grad = ca.Function("gbar", [zs, lam_g], [ca.gradient(ca.dot(lam, self.tau.map(4 * M)(
                zs[:n, :], zs[n:2 * n, :], zs[2 * n:, :])), zs)])
            curvature = ca.Function("curvature", [w, p, gs], [ca.hessian(ca.dot(gs, points), w)[0]])
            H = H + curvature(w, p, grad(points, lam_g))
        return ca.Function("hess_lag", [w, p, lam_f, lam_g], [ca.triu(H)], ["x", "p", "lam_f", "lam_g"],
                           ["triu_hess_gamma_x_x"])

    def pack(self, X, A, U, T):
        """The flat ``w`` of ``X`` (``2n x (M+1)``), ``A`` (``n x 4M``), ``U`` (``n x N``), ``T`` (broadcast)."""
        n, M, N = self.n, self.M, self.N
        parts = [np.broadcast_to(np.asarray(X, dtype=float), (2 * n, M + 1)).reshape(-1, order="F"),
                 np.broadcast_to(np.asarray(A, dtype=float), (n, 4 * M)).reshape(-1, order="F"),
                 np.broadcast_to(np.asarray(U, dtype=float), (n, N)).reshape(-1, order="F")]
        if self.T is not None:
            parts.append([float(T)])
        return np.concatenate([np.asarray(x, dtype=float).ravel() for x in parts])

    def unpack(self, w):
        """``(X, U)``: the states on the integration grid (``2n x (M+1)``) and the torques (``n x N``)."""
        n, M, N = self.n, self.M, self.N
        c = np.cumsum([0] + self.sizes)
        return w[c[0]:c[1]].reshape((2 * n, M + 1), order="F"), w[c[2]:c[3]].reshape((n, N), order="F")


class _Progress(ca.Callback):
    """IPOPT's iteration callback: ``report(iteration, cost, max_defect)`` when ``report`` is set."""

    def __init__(self, nx, ng):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.report, self.k = nx, ng, None, 0
        self.construct("plan_progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        if self.report is None:
            return [0]
        g = np.asarray(arg[2], dtype=float).reshape(-1)
        self.report(self.k, float(arg[1]), float(np.abs(g).max()) if g.size else 0.0)
        self.k += 1
        return [0]


def _solver_key(*options):
    """The memo key of a solver (``None`` when an option cannot be part of one)."""
    import json
    *rest, solver_options = options
    try:
        extra = json.dumps(solver_options or {}, sort_keys=True)
    except TypeError:
        return None
    return ("functions", "plan_solver", *[x.value if hasattr(x, "value") else x for x in rest], extra)


def _build_solver(robot, N, S, min_time, pose, friction, backend, acceleration_weight, max_iterations, tolerance,
                  solver_options):
    """``(solver, transcription, progress callback, backend)`` of one problem shape; its parameters ``p`` are
    the duration and, for a goal pose, ``T_goal`` (column-major), so one solver serves every start and goal."""
    n = robot.n
    tau_p, hess_p, used = point_functions(robot, friction=friction, backend=backend)
    nlp = _Transcription(tau_p, hess_p, n, N, S, min_time)
    p = ca.MX.sym("p", 1 + (16 if pose else 0))
    T = nlp.T if min_time else p[0]
    h = T / N
    g_dyn, g_rest = nlp.constraints(h)
    if pose:
        T_goal = ca.reshape(p[1:], 4, 4)
        Tq = robot.function("fk")(nlp.q_final)
        Rd = Tq[0:3, 0:3].T @ T_goal[0:3, 0:3]
        g_rest = ca.vertcat(g_rest, Tq[0:3, 3] - T_goal[0:3, 3],
                            ca.vertcat(Rd[2, 1] - Rd[1, 2], Rd[0, 2] - Rd[2, 0], Rd[1, 0] - Rd[0, 1]))
    g = ca.vertcat(g_dyn, g_rest)
    _, _, _, eff = _limits(robot)
    scale = np.where(np.isfinite(eff), eff, 1.0)
    if min_time:
        J = T + TIME_REGULARIZATION * h * ca.sumsqr(nlp.U / ca.DM(np.tile(scale[:, None], (1, N)))) / n
    else:
        J = h * ca.sumsqr(nlp.U) + float(acceleration_weight) * h / (4 * S) * ca.sumsqr(nlp.A)
    cb = _Progress(nlp.w.shape[0], g.shape[0])
    opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "hess_lag": nlp.hessian(J, g_rest, h, p),
            "ipopt.max_iter": int(max_iterations), "ipopt.tol": float(tolerance), "ipopt.constr_viol_tol": 1e-9,
            "ipopt.bound_relax_factor": 0.0, "ipopt.mumps_pivot_order": 0, "iteration_callback": cb,
            **(solver_options or {})}
    solver = ca.nlpsol("plan", "ipopt", {"x": nlp.w, "p": p, "f": J, "g": g}, opts)
    return solver, nlp, cb, used


def plan(robot, start, goal=None, *, pose=None, duration=None, min_time=False, intervals=50, start_qd=None,
         goal_qd=None, friction=True, substeps=1, backend="auto", max_iterations=1000, tolerance=1e-8,
         acceleration_weight=ACCELERATION_WEIGHT, progress=None, solver_options=None) -> Trajectory:
    """A minimum-torque (or minimum-time) trajectory from rest at ``start`` to ``goal`` (or ``pose``).

    Parameters
    ----------
    robot : Robot -- numeric (no free parameters).
    start : (n,) -- ``q`` at ``t = 0``; ``start_qd`` its velocity (default 0).
    goal : (n,), optional -- ``q`` at the end; with ``pose`` it seeds the IK of the goal.
    pose : (4, 4), optional -- the tool pose at the end (``T_world_tool``), instead of ``goal``.
    duration : float, optional -- ``T`` [s]; default :func:`default_duration`; with ``min_time`` the guess.
    min_time : bool -- minimise ``T`` (torque-regularised) instead of the torque integral.
    intervals : int -- ``N``, the number of shooting intervals (``N + 1`` samples).
    goal_qd : (n,), optional -- the velocity at the end (default 0).
    friction : bool -- integrate the dynamics with the friction model (default) or the rigid bodies alone.
    substeps : int -- RK4 steps per interval (the samples are exactly this integration of ``qdd`` with the
        torques held).
    backend : ``auto``, ``c`` or ``casadi`` -- how ``tau``, its derivatives and Hessian run (``auto``:
        compiled C when a compiler is found).
    acceleration_weight : float -- ``w`` of the minimum-torque cost's ``w int |qdd|^2 dt`` term.
    max_iterations, tolerance : IPOPT's ``max_iter`` and ``tol``.
    progress : callable, optional -- ``progress(iteration, cost, max_defect)`` after every IPOPT iteration.
    solver_options : dict, optional -- more options for CasADi's ``nlpsol`` (``{"ipopt.print_level": 5}``).

    Returns
    -------
    Trajectory -- ``success`` False (and IPOPT's ``status``) when IPOPT did not solve the problem.

    Raises
    ------
    InputError -- for bad input: states of the wrong size or not finite, outside the joint (or velocity)
        limits, a duration or interval count that is not positive.
    """
    if robot.free_parameters:
        raise InputError(f"parameter {robot.free_parameters[0]} has no value; planning needs numbers")
    n = robot.n
    lo, hi, vel, eff = _limits(robot)
    q0 = _state(start, n, "--from")
    _within(robot, q0, lo, hi, "--from")
    qd0 = np.zeros(n) if start_qd is None else _state(start_qd, n, "--from-qd")
    qd1 = np.zeros(n) if goal_qd is None else _state(goal_qd, n, "--to-qd")
    _within(robot, qd0, -vel, vel, "--from-qd", "velocity limits")
    _within(robot, qd1, -vel, vel, "--to-qd", "velocity limits")
    with np.errstate(all="ignore"):
        tau0 = robot.numeric("tau", friction=friction)(q0, qd0, np.ones(n))
    if not np.all(np.isfinite(tau0)):
        raise InputError(f"{robot.name}'s dynamics at --from are not finite (products of the model's masses, "
                         f"lengths and inertias overflow a double); nothing planned: give the values in "
                         f"moderate units")
    if not (isinstance(intervals, (int, np.integer)) and 1 <= intervals <= MAX_INTERVALS):
        raise InputError(f"--intervals must be an integer from 1 to {MAX_INTERVALS}, got {intervals!r}")
    if not (isinstance(substeps, (int, np.integer)) and 1 <= substeps <= MAX_SUBSTEPS):
        raise InputError(f"--substeps must be an integer from 1 to {MAX_SUBSTEPS}, got {substeps!r}")
    if intervals * substeps > MAX_PLAN_STEPS:
        raise InputError(f"--intervals x --substeps = {intervals * substeps}: at most {MAX_PLAN_STEPS} integration "
                         f"steps (docs/cli.md, 'Bounds')")
    if not (isinstance(max_iterations, (int, np.integer)) and 1 <= max_iterations <= MAX_ITERATIONS):
        raise InputError(f"--max-iterations must be an integer from 1 to {MAX_ITERATIONS}, got {max_iterations!r}")
    if not (np.isfinite(acceleration_weight) and 0 <= acceleration_weight <= 1e6):
        raise InputError(f"the acceleration weight must be a number from 0 to 1e6, got {acceleration_weight!r}")
    if duration is not None and not (np.isfinite(duration) and 0 < duration <= MAX_PERIOD):
        raise InputError(f"--duration must be a positive number of seconds, at most {MAX_PERIOD:g}, got {duration!r}")
    q1 = None if goal is None else _state(goal, n, "--to")
    if q1 is not None:
        _within(robot, q1, lo, hi, "--to")
    T_goal = None
    if pose is not None:
        T_goal = np.asarray(pose, dtype=float)
        if T_goal.shape != (4, 4) or not np.all(np.isfinite(T_goal)):
            raise InputError("--pose must give a finite 4 x 4 transform")
        q1 = _goal_configuration(robot, T_goal, q1 if q1 is not None else q0)
    if q1 is None:
        raise InputError("give the goal: --to Q1 or --pose X,Y,Z,ROLL,PITCH,YAW")
    N = int(intervals)
    T0 = float(duration) if duration is not None else default_duration(q1 - q0, vel)
    if not (math.isfinite(T0) and 0 < T0 <= MAX_PERIOD):
        raise InputError(f"the duration the velocity limits need, {T0:g} s, is beyond {MAX_PERIOD:g} s; give --duration")

    key = _solver_key(N, int(substeps), min_time, T_goal is not None, friction, backend, acceleration_weight,
                      max_iterations, tolerance, solver_options)
    built = robot.memo.get(key, lambda: _build_solver(robot, N, int(substeps), min_time, T_goal is not None,
                                                      friction, backend, acceleration_weight, max_iterations,
                                                      tolerance, solver_options)) if key else \
        _build_solver(robot, N, int(substeps), min_time, T_goal is not None, friction, backend, acceleration_weight,
                      max_iterations, tolerance, solver_options)
    solver, nlp, cb, used = built
    S, M = nlp.S, nlp.M
    params = [T0] + ([] if T_goal is None else list(T_goal.reshape(-1, order="F")))

    # bounds: limits on every state of the integration grid, boundary states fixed
    X_lo = np.tile(np.concatenate([lo, -vel])[:, None], (1, M + 1))
    X_hi = np.tile(np.concatenate([hi, vel])[:, None], (1, M + 1))
    X_lo[:, 0] = X_hi[:, 0] = np.concatenate([q0, qd0])
    X_lo[n:, M] = X_hi[n:, M] = qd1
    if T_goal is None:
        X_lo[:n, M] = X_hi[:n, M] = q1
    lbx = nlp.pack(X_lo, -math.inf, -eff[:, None], T0 / 50)
    ubx = nlp.pack(X_hi, math.inf, eff[:, None], T0 * 20)
    # the initial guess: the quintic on the grid and at the RK4 stage times, its inverse dynamics as torques
    dt = T0 / M
    grid = np.arange(M + 1) * dt
    qg, qdg, qddg = quintic(q0, qd0, q1, qd1, T0, grid)
    stage_t = (np.array(RK4_C)[:, None] + np.arange(M)[None, :]).reshape(-1) * dt
    Ag = quintic(q0, qd0, q1, qd1, T0, stage_t)[2].T
    Xg = np.vstack([np.clip(qg, lo, hi).T, np.clip(qdg, -vel, vel).T])
    tau_f = robot.numeric("tau", friction=friction)
    ug = np.array([np.clip(tau_f(qg[k * S], qdg[k * S], qddg[k * S]), -eff, eff) for k in range(N)]).T
    x0 = np.clip(nlp.pack(Xg, Ag, ug, T0), lbx, ubx)
    cb.report, cb.k = progress, 0
    t0 = time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=0, ubg=0, p=params)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    xs = np.asarray(sol["x"], dtype=float).reshape(-1)
    return _trajectory(robot, nlp, xs, T0, min_time, friction, status, int(stats.get("iter_count", 0)), elapsed,
                       float(sol["f"]), used, (lo, hi, vel, eff))


def _goal_configuration(robot, T_goal, seed):
    from ..inverse_kinematics.solver import solve
    res = solve(robot, T_goal, q0=seed)
    if not res.success:
        raise PlanError(f"--pose: the goal pose is not reachable within the joint limits (IK: position error "
                        f"{res.position_error:.3g} m, rotation error {res.rotation_error:.3g} rad)")
    return np.asarray(res.q, dtype=float)


class PlanError(RuntimeError):
    """The problem has no solution the planner could find (an unreachable goal pose)."""


def _trajectory(robot, nlp, xs, T0, min_time, friction, status, iterations, elapsed, cost, backend, limits):
    n, N, S = nlp.n, nlp.N, nlp.S
    Xgrid, Ut = nlp.unpack(xs)
    X, U = Xgrid[:, ::S].T, Ut.T
    T = float(xs[-1]) if min_time else T0
    q, qd = X[:, :n], X[:, n:]
    lo, hi, vel, eff = limits
    tau_f = robot.numeric("tau", friction=friction)
    qdd_f = robot.numeric("qdd", friction=friction)
    hold = tau_f(q[N], qd[N], np.zeros(n))               # keeps the final state: qdd = 0
    tau = np.vstack([U, hold[None, :]])
    qdd = np.array([qdd_f(q[k], qd[k], tau[k]) for k in range(N + 1)])
    return Trajectory(robot=robot.name, joint_names=list(robot.joint_names), t=np.linspace(0.0, T, N + 1), q=q,
                      qd=qd, qdd=qdd, tau=tau, success=status in SOLVED, status=status, iterations=iterations,
                      time_s=elapsed, cost=cost, objective="time" if min_time else "torque", backend=backend.value,
                      limits={"q": (lo, hi), "qd": (-vel, vel), "tau": (-eff, eff)})
