"""Inverse kinematics: ``symkin.ik(robot, T_target, q0=None, method=...)`` -> :class:`IKResult`.

(``symkin.ik`` is :func:`solve` of this module, ``symkin.inverse_kinematics``.)

Find ``q`` within the joint limits with ``T_world_tool(q) = T_target`` (a 4x4 pose).
Success means position error ``|p - p_t| < tolerance`` [m] and rotation error
``angle(R^T R_t) < tolerance`` [rad] (default 1e-5 both; position only with
``position_only=True``), with ``q`` within the limits.

Methods (:class:`IKMethod`):

* ``auto`` (default) -- the fast path ``lm`` with random restarts for 80 % of the time budget,
  then ``ipopt`` from the seed and from random starts for the rest; the best ``q`` is returned.
* ``lm`` -- damped least squares / Levenberg--Marquardt on ``xi = log(T(q)^-1 T_t)`` with the
  body Jacobian, limits by projection, stall detection and seeded random restarts. The
  iteration is one CasADi SX graph (:mod:`symkin.inverse_kinematics.compiled`), evaluated in chunks of
  iterations by CasADi (``backend="casadi"``) or, with ``backend="c"``, compiled to C
  (:mod:`symkin.codegen.ik`, the same code ``symkin export --functions ik`` writes) and
  called once per solve through ctypes.
* ``ipopt`` -- the nonlinear programs of :mod:`symkin.inverse_kinematics.nlp` (bounds = joint limits, exact
  derivatives), built once per robot: the solution nearest ``q0`` subject to the pose, from the
  seed; else least squares on the pose error (from the seed, then random starts) followed by
  the nearest-solution program; each answer polished by ``lm`` steps.
* textbook iterations, for teaching (plain Python loops over the CasADi FK/Jacobian):
  ``newton`` (inverse Jacobian, square only), ``pinv`` (pseudo-inverse), ``transpose``
  (Jacobian transpose with Buss's step length), ``dls`` (damped least squares, fixed damping).
* ``analytic`` -- the closed form derived from the arm's geometry (:mod:`symkin.inverse_kinematics.closed_form`:
  spherical wrists, three parallel axes, planar arms and the SCARA, 7-DoF arms with a joint
  given in ``free``); ``IKResult.solutions`` holds every solution, ``q`` the one nearest the seed
  within the limits (else the nearest); an arm without a closed form raises ``NoClosedFormError``.

An unreachable target is not an error: the result has ``success=False`` and the best ``q``
found (smallest position + rotation error). Bad input (a NaN, a non-rigid target, a seed
of the wrong length) raises ``ValueError`` with a message saying what is wrong.
"""
from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from . import c_solver  # the one door to the compiled C (backend="c")
from ..choices import Runtime
from .compiled import check_numeric
from .problem import (AUTO_LM_SHARE, DEFAULT_TIME_BUDGET, DEFAULT_TOLERANCE, IKMethod,
                      IKResult, _attempt_seeds, _Best, _Problem, check_seed, check_target, midpoint,
                      within_limits, wrap_continuous)
from . import task
from .textbook import run_textbook


def solve(robot, target, q0=None, method=IKMethod.AUTO, *, position_only=False, tolerance=DEFAULT_TOLERANCE,
          time_budget=DEFAULT_TIME_BUDGET, max_attempts=None, max_iterations=None, seed=0,
          backend=Runtime.AUTO, lower=None, upper=None, regularization=1e-6, damping=None, free=None,
          mask=None) -> IKResult:
    """Inverse kinematics of the tool pose; see the module docstring.

    Parameters
    ----------
    robot : Robot
    target : (4, 4) array_like -- ``T_world_tool`` to reach.
    q0 : (n,) array_like, optional -- the seed (default: the midpoint of the joint limits).
    method : IKMethod or str -- ``auto``, ``lm``, ``ipopt``, ``newton``, ``pinv``, ``transpose``,
        ``dls``, ``analytic``.
    position_only : bool -- reach the position only (orientation free).
    tolerance : float -- success threshold for both errors (m, rad).
    time_budget : float -- seconds after which no new attempt starts (restarts stop).
    max_attempts : int, optional -- cap on the seed + random restarts (default: the time budget decides).
    max_iterations : int, optional -- per attempt (default 100; ``transpose`` 2000).
    seed : int or None -- of the random restarts (an int makes results reproducible).
    backend : ``auto``, ``casadi`` or ``c`` -- how the fast path is evaluated (``auto``: C when a
        compiler is found, else CasADi; position-only always uses CasADi). The textbook methods and
        ``analytic`` do not run the fast path: for them nothing is compiled.
    lower, upper : (n,) array_like, optional -- joint limits (default: the robot's).
    regularization : float -- ``mu`` of the IPOPT cost's pull toward ``q0``.
    damping : float, optional -- ``dls``: the fixed damping ``lambda`` (default 0.01).
    free : dict, optional -- ``analytic``: ``{joint name: value}`` for joints given rather than solved
        (``q7`` of a 7-DoF arm).
    mask : str or sequence, optional -- the task components to reach (``"x,y,yaw"``, ``("x", "y", "rz")``
        or six 0/1 flags; :mod:`symkin.inverse_kinematics.task`), the others free; the errors are then
        those of the masked components. Every method takes it (``analytic``: when the components left
        free are ones the arm cannot change, or the rotation of a position-only closed form).

    A full-pose target of an arm that moves in fewer than six components (fewer than six joints, or
    a planar arm) that it cannot match in full fails fast, with ``IKResult.hint`` naming the
    components it can meet. Revolute joints without limits come back wrapped into (-pi, pi].

    Returns
    -------
    IKResult
    """
    if robot.multi_dof:
        raise ValueError(robot.multi_dof_refusal(
            "this solver is for chains of 1-DoF joints; give the target per frame, symkin.ik(robot, {frame: pose}) "
            "(CLI --target FRAME=X,Y,Z[,ROLL,PITCH,YAW]), the whole-body solver"))
    method = IKMethod.parse(method)
    backend = Runtime.parse(backend)
    check_numeric(robot)
    T = check_target(target)
    if free and method is not IKMethod.ANALYTIC:
        raise ValueError("free (joints given rather than solved) goes with method 'analytic'; for the numeric "
                         "methods pin a joint with lower/upper")
    lo, hi = _limits(robot, lower, upper)
    if q0 is None and lower is None and upper is None:
        q_seed = _spec_limits(robot).middle.copy()
    else:
        q_seed = check_seed(robot, q0, lo, hi)
    check_options(tolerance=tolerance, time_budget=time_budget, regularization=regularization,
                  damping=damping, max_attempts=max_attempts, max_iterations=max_iterations)
    flags = task.parse_mask(mask)
    flags = None if flags == task.FULL else flags
    if flags is not None and position_only:
        raise ValueError("give either position_only or mask (position_only is mask 'x,y,z')")
    if backend is Runtime.C and position_only:
        raise ValueError("backend 'c' solves the full pose or a mask; use backend 'casadi' (or 'auto') for "
                         "position_only, or mask 'x,y,z'")
    asked = method
    reach = task.full_pose_check(robot, T, float(tolerance)) if flags is None and not position_only else None
    if reach is not None and reach.out_of_reach:     # the best q of what the arm can meet; not a success
        flags = tuple(i in robot.task_rows() for i in range(6))
    elif reach is not None and reach.overdetermined:
        # a few fast-path attempts find a full pose that is there (a target made from a joint vector);
        # more restarts, or IPOPT, would only find other least-squares minima
        max_attempts = OVERDETERMINED_ATTEMPTS if max_attempts is None else max_attempts
        method = IKMethod.LM if method is IKMethod.AUTO else method
    if method in FAST_PATH:
        backend = _pick_backend(robot, backend, position_only)
    if method is not IKMethod.ANALYTIC:
        _prepare(robot, method, backend, position_only, flags)
    # the clock starts after the one-time builds (CasADi functions, NLPs, the compiled C)
    start = time.perf_counter()
    prob = _Problem(robot, T, q_seed, lo, hi, float(tolerance), bool(position_only), seed, start + float(time_budget))
    prob.seed_given = q0 is not None
    prob.mask = flags
    result = _solve(prob, method, backend, max_attempts, max_iterations, regularization, damping, free, start)
    result.q = wrap_continuous(robot, result.q, lower, upper)
    result.method = asked.value
    if reach is not None and (reach.out_of_reach or not result.success):
        prob.mask = None                    # the full pose was asked: its errors, and why it is out of reach
        prob._errors = None
        err = prob.errors(result.q)
        result.success = False
        result.position_error, result.rotation_error = float(err[0]), float(err[1])
        result.hint = reach.hint
    return result


#: the methods that run the fast path (the damped-least-squares step, evaluated by the ``backend``: CasADi or
#: the compiled C); IPOPT polishes its answer with it. The textbook methods and ``analytic`` never call it,
#: so they neither pick a backend nor compile the C solver (1-1.5 s of a compiler for the first solve)
FAST_PATH = (IKMethod.AUTO, IKMethod.LM, IKMethod.IPOPT)

#: attempts of a full-pose solve for an arm with fewer joints than the components it moves in
#: (a full pose is reached only by coincidence, e.g. a target made from a joint vector)
OVERDETERMINED_ATTEMPTS = 20


def _solve(prob, method, backend, max_attempts, max_iterations, regularization, damping, free, start):
    lo, hi, time_budget = prob.lower, prob.upper, prob.deadline - start
    if method is IKMethod.ANALYTIC:
        return _analytic(prob, free)
    if method in (IKMethod.AUTO, IKMethod.LM):
        share = AUTO_LM_SHARE if method is IKMethod.AUTO else 1.0
        best = _run_lm(prob, backend, max_attempts, max_iterations, start + share * float(time_budget))
        if method is IKMethod.AUTO and not prob.ok(best.err):
            best = _run_ipopt(prob, best, max_attempts, regularization, backend)
    elif method is IKMethod.IPOPT:
        best = _run_ipopt(prob, None, max_attempts, regularization, backend)
    else:
        best = run_textbook(prob, method, max_attempts, max_iterations, damping)
    q, err = best.q, best.err
    return IKResult(success=prob.ok(err) and within_limits(q, lo, hi), q=q, position_error=float(err[0]),
                    rotation_error=float(err[1]), iterations=prob.iterations, time_s=time.perf_counter() - start,
                    method=method.value, attempts=prob.attempts, messages=prob.messages)


def _number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def check_options(tolerance, time_budget, regularization, damping, max_attempts, max_iterations):
    """Every numeric option finite and in range; one ``ValueError`` naming the option otherwise."""
    for name, v in (("tolerance", tolerance), ("time_budget", time_budget)):
        if not (_number(v) and v > 0):
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    if not (_number(regularization) and regularization >= 0):
        raise ValueError(f"regularization must be a finite number >= 0, got {regularization!r}")
    if damping is not None and not (_number(damping) and damping > 0):
        raise ValueError(f"damping must be a finite number > 0, got {damping!r}")
    for name, v in (("max_attempts", max_attempts), ("max_iterations", max_iterations)):
        if v is not None and not (isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= 1):
            raise ValueError(f"{name} must be a whole number >= 1, got {v!r}")


class _SpecLimits(NamedTuple):
    lower: np.ndarray
    upper: np.ndarray
    middle: np.ndarray           # the default seed


def _spec_limits(robot) -> _SpecLimits:
    """The spec's joint limits as arrays, and their midpoint (memoised on the robot)."""

    def compute():
        lo, hi = np.array(robot.lower, dtype=float), np.array(robot.upper, dtype=float)
        return _SpecLimits(lo, hi, midpoint(lo, hi))
    return robot.memo.get(("ik", "limits"), compute)


def _limits(robot, lower, upper):
    if lower is None and upper is None:
        spec = _spec_limits(robot)
        return spec.lower, spec.upper
    lo = np.array(robot.lower if lower is None else lower, dtype=float).reshape(-1)
    hi = np.array(robot.upper if upper is None else upper, dtype=float).reshape(-1)
    if lo.shape[0] != robot.n or hi.shape[0] != robot.n or np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
        raise ValueError(f"lower and upper need {robot.n} numbers each")
    if np.any(lo > hi):
        raise ValueError("a joint's lower limit is above its upper limit")
    return lo, hi


def _prepare(robot, method, backend, position_only, mask=None):
    """Build (once per robot; cached) what ``method`` will call."""
    key = ("ik", "prepared", method, backend, position_only) + ((mask,) if mask else ())

    def build():
        from . import compiled as ik_fast
        from . import nlp as ik_nlp
        ik_fast.errors_function(robot, mask)
        if method in FAST_PATH:
            if backend is Runtime.C:
                c_solver.solver(robot)
            else:
                ik_fast.chunk_function(robot, ik_fast.CHECK_EVERY, position_only, mask=mask)
        if method in (IKMethod.AUTO, IKMethod.IPOPT):
            ik_nlp.nlp_solver(robot, position_only, mask)
            ik_nlp.nearest_solver(robot, position_only, mask)
        if method in (IKMethod.NEWTON, IKMethod.PINV, IKMethod.TRANSPOSE, IKMethod.DLS):
            robot.function("fk")
            robot.function("jacobian", frame="base" if position_only or mask else "body")
        return True
    robot.memo.get(key, build)


def _pick_backend(robot, backend, position_only):
    """``auto``: the compiled C when it builds (a compiler is found), else CasADi; position-only is CasADi."""
    if backend is not Runtime.AUTO:
        return backend
    if position_only:
        return Runtime.CASADI
    key = ("ik", "backend_auto",)

    def compute():
        choice = Runtime.CASADI
        if c_solver.available():
            try:
                c_solver.solver(robot)
                choice = Runtime.C
            except (RuntimeError, OSError) as exc:
                import warnings
                warnings.warn(f"IK falls back to the CasADi backend: {exc}".splitlines()[0], stacklevel=3)
        return choice
    return robot.memo.get(key, compute)


# -- the fast path ------------------------------------------------------------


def _run_lm(prob, backend, max_attempts, max_iterations, deadline):
    from . import compiled as ik_fast
    iters = int(max_iterations or ik_fast.ATTEMPT_ITERATIONS)
    if backend is Runtime.C:
        return _run_lm_c(prob, max_attempts, iters, deadline)
    import casadi as ca
    CHUNK = ik_fast.CHECK_EVERY
    F = ik_fast.chunk_function(prob.robot, CHUNK, prob.position_only, mask=prob.mask)
    T, lo, hi = ca.DM(prob.T), ca.DM(prob.lower), ca.DM(prob.upper)
    best = _Best(prob.q0, prob.errors(prob.q0), prob.position_only)
    saved, prob.deadline = prob.deadline, deadline
    try:
        for x0 in _attempt_seeds(prob, max_attempts):
            x = ca.DM(x0)
            prev = math.inf
            for _ in range(max(1, -(-iters // CHUNK))):
                x, e = F(x, T, lo, hi)
                prob.iterations += CHUNK
                err = np.array(e, dtype=float).reshape(-1)
                best.offer(np.array(x, dtype=float).reshape(-1), err)
                if prob.ok(err):
                    x, e = F(x, T, lo, hi)          # polish: one more chunk, kept when it is better
                    best.offer(np.array(x, dtype=float).reshape(-1), np.array(e, dtype=float).reshape(-1))
                    return best
                s = best._score(err)
                if s > ik_fast.STALL_RATIO * prev:       # stalled: restart
                    break
                prev = s
    finally:
        prob.deadline = saved
    return best


def _run_lm_c(prob, max_attempts, iters, deadline):
    solver = c_solver.solver(prob.robot)
    budget = max(deadline - time.perf_counter(), 1e-9)
    status, q, err, it, att = solver(prob.T, prob.q0, prob.lower, prob.upper, prob.tol, iters,
                                2 ** 31 - 1 if max_attempts is None else int(max_attempts), budget,
                                _c_seed(prob.seed), prob.mask)
    if status < 0:
        raise ValueError("the compiled IK rejected its input (non-finite target, seed or limits)")
    prob.iterations += it
    prob.attempts += att
    return _Best(q, err, prob.position_only)


def _c_seed(seed):
    if seed is None:
        return int(np.random.SeedSequence().generate_state(1, np.uint64)[0])
    return int(seed) & 0xFFFFFFFFFFFFFFFF


def _polish(prob, q, backend):
    """A few fast-path iterations from ``q`` (no restarts): IPOPT's answer to full precision."""
    saved_q0, saved_att = prob.q0, prob.attempts
    prob.q0 = q
    try:
        best = _run_lm(prob, backend if not prob.position_only else Runtime.CASADI, 1, 30, math.inf)
    finally:
        prob.q0, prob.attempts = saved_q0, saved_att
    return best


# -- IPOPT --------------------------------------------------------------------


def _run_ipopt(prob, best, max_attempts, mu, backend):
    """IPOPT from the seed and random starts; what CasADi and IPOPT print goes to ``prob.messages``
    (and the ``symkin.ik`` logger), not to the user's terminal."""
    from .messages import captured_output
    with captured_output(prob.messages):
        return _run_ipopt_quiet(prob, best, max_attempts, mu, backend)


def _run_ipopt_quiet(prob, best, max_attempts, mu, backend):
    from .nlp import solve_nearest, solve_nlp
    if best is None:
        best = _Best(prob.q0, prob.errors(prob.q0), prob.position_only)
    for k, x0 in enumerate(_attempt_seeds(prob, max_attempts)):
        if k == 0 and prob.seed_given:
            # from the seed, the nearest-solution program directly: for a seed near a solution
            # it finds the one nearest q0, where least squares may slide to another branch
            q, it = solve_nearest(prob.robot, prob.T, x0, prob.q0, prob.lower, prob.upper,
                                  position_only=prob.position_only, mask=prob.mask)
            prob.iterations += it
            direct = _polish(prob, q, backend)
            best.offer(direct.q, direct.err)
            if prob.ok(direct.err):
                break
        q, it = solve_nlp(prob.robot, prob.T, x0, prob.q0, prob.lower, prob.upper, mu=mu,
                          position_only=prob.position_only, mask=prob.mask)
        prob.iterations += it
        polished = _polish(prob, q, backend)
        if prob.ok(polished.err) and prob.seed_given:
            # stage 2: the solution nearest the seed q0 on the self-motion manifold
            q2, it = solve_nearest(prob.robot, prob.T, polished.q, prob.q0, prob.lower, prob.upper,
                                   position_only=prob.position_only, mask=prob.mask)
            prob.iterations += it
            nearest = _polish(prob, q2, backend)
            if prob.ok(nearest.err):
                polished = nearest
        best.offer(polished.q, polished.err)
        if prob.ok(best.err):
            break
    return best


# -- analytic -------------------------------------------------------------------


def _analytic(prob, free):
    """Every closed-form solution (:func:`symkin.inverse_kinematics.closed_form.ik_all`); ``q`` the one nearest
    the seed within the limits (else the nearest of all)."""
    from .closed_form import ik_all
    T, position_only = _analytic_target(prob)
    sols = ik_all(prob.robot, T, free=free, position_only=position_only)
    cands = [np.array(q) for q in sols.solutions]
    inside = [within_limits(q, prob.lower, prob.upper) for q in cands]
    if cands:
        k = min(range(len(cands)), key=lambda i: (not inside[i], float(np.linalg.norm(cands[i] - prob.q0))))
        q = cands[k]
    else:   # outside the workspace: no solution; report the seed
        q = prob.q0
    err = prob.errors(q)
    return IKResult(success=bool(cands) and inside[k] and prob.ok(err), q=np.array(q, dtype=float),
                    position_error=float(err[0]), rotation_error=float(err[1]), iterations=0,
                    time_s=sols.time_s, method=IKMethod.ANALYTIC.value, attempts=1, solutions=cands)


def _analytic_target(prob):
    """The target and ``position_only`` the closed form solves for ``prob``'s mask: the components
    left free must be ones the arm cannot change (projected onto the arm's own), or, for a mask of
    position components only, the rotation (a position-only closed form)."""
    if not prob.mask:
        return prob.T, prob.position_only
    moving = set(prob.robot.task_rows(limit=False))
    free = [i for i in range(6) if not prob.mask[i] and i in moving]
    if free and not (all(i >= 3 for i in free) and not any(prob.mask[3:])):
        raise ValueError(f"method 'analytic' with mask {task.names(prob.mask)!r}: the closed form needs every "
                         f"component {prob.robot.name} moves in ({task.names([i in moving for i in range(6)])}) "
                         f"or its position only; use a numeric method (lm, ipopt, ...) for this mask")
    return task.project_target(prob.robot, prob.T), bool(free)


__all__ = ["solve", "IKResult", "IKMethod", "Runtime", "DEFAULT_TOLERANCE", "DEFAULT_TIME_BUDGET", "check_target"]
