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
  iteration is one CasADi SX graph (:mod:`symkin.ik_fast`), evaluated in chunks of
  iterations by CasADi (``backend="casadi"``) or, with ``backend="c"``, compiled to C
  (:mod:`symkin.codegen.ik`, the same code ``symkin export --functions ik`` writes) and
  called once per solve through ctypes.
* ``ipopt`` -- the nonlinear programs of :mod:`symkin.ik_nlp` (bounds = joint limits, exact
  derivatives), built once per robot: the solution nearest ``q0`` subject to the pose, from the
  seed; else least squares on the pose error (from the seed, then random starts) followed by
  the nearest-solution program; each answer polished by ``lm`` steps.
* textbook iterations, for teaching (plain Python loops over the CasADi FK/Jacobian):
  ``newton`` (inverse Jacobian, square only), ``pinv`` (pseudo-inverse), ``transpose``
  (Jacobian transpose with Buss's step length), ``dls`` (damped least squares, fixed damping).
* ``analytic`` -- the closed form derived from the arm's geometry (:mod:`symkin.ik_closed_form`:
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
from dataclasses import dataclass, field

import numpy as np

from . import lie
from .choices import Choice
from .engines import NUMPY
from .ik_fast import check_numeric


class IKMethod(Choice):
    AUTO = "auto"
    LM = "lm"
    IPOPT = "ipopt"
    NEWTON = "newton"
    PINV = "pinv"
    TRANSPOSE = "transpose"
    DLS = "dls"
    ANALYTIC = "analytic"

    @classmethod
    def what(cls):
        return "IK method"


class Backend(Choice):
    AUTO = "auto"       # C when a compiler is available (compiled once, cached on disk), else CasADi
    CASADI = "casadi"   # CasADi's virtual machine, no compiler needed
    C = "c"             # the generated C, compiled once per robot (needs a C compiler)

    @classmethod
    def what(cls):
        return "IK backend"


@dataclass
class IKResult:
    """The outcome of one IK solve. Errors are of ``q`` (the solution or the best found)."""
    success: bool
    q: np.ndarray
    position_error: float            # |p(q) - p_t| [m]
    rotation_error: float            # angle of R(q)^T R_t [rad]
    iterations: int                  # iterations (steps) over all attempts
    time_s: float                    # wall time of the solve (after the one-time builds)
    method: str
    attempts: int = 1                # the seed plus restarts
    solutions: list = field(default_factory=list)   # analytic: every branch

    def as_dict(self, robot_name=None) -> dict:
        d = {"success": bool(self.success), "q": [float(v) for v in self.q],
             "position_error": float(self.position_error), "rotation_error": float(self.rotation_error),
             "iterations": int(self.iterations), "time_s": float(self.time_s), "method": self.method}
        if robot_name is not None:
            d = {"robot": robot_name, **d}
        return d


DEFAULT_TOLERANCE = 1e-5
DEFAULT_TIME_BUDGET = 0.2
#: ``auto``: the fraction of the time budget for the fast path's restarts before IPOPT takes over
#: (restarts of the fast path solve hard targets sooner than IPOPT, which needs ~5 ms a solve)
AUTO_LM_SHARE = 0.8


# ----------------------------------------------------------------------------
# input checks


def check_target(target) -> np.ndarray:
    """A finite 4x4 rigid transform (rotation orthonormal to 1e-6, last row 0 0 0 1), else ValueError.

    Checked on Python floats: a handful of NumPy calls would cost more than a fast solve.
    """
    try:
        T = np.array(target, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("the IK target must be a 4x4 pose (array of numbers)") from None
    if T.shape != (4, 4):
        raise ValueError(f"the IK target must be a 4x4 pose, got shape {T.shape}")
    (a, b, c, x), (d, e, f, y), (g, h, i, z), last = T.tolist()
    if not all(map(math.isfinite, (a, b, c, x, d, e, f, y, g, h, i, z, *last))):
        raise ValueError("the IK target contains NaN or infinity; give a finite 4x4 pose")
    # R^T R - I, its six distinct entries
    worst = max(abs(a * a + d * d + g * g - 1), abs(b * b + e * e + h * h - 1), abs(c * c + f * f + i * i - 1),
                abs(a * b + d * e + g * h), abs(a * c + d * f + g * i), abs(b * c + e * f + h * i))
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if not (worst < 1e-6 and det > 0 and max(abs(last[0]), abs(last[1]), abs(last[2]), abs(last[3] - 1)) < 1e-12):
        raise ValueError("the IK target is not a rigid transform (its rotation block must be orthonormal "
                         "with det +1 and its last row 0 0 0 1)")
    return T


def check_seed(robot, q0, lower, upper) -> np.ndarray:
    if q0 is None:
        return midpoint(lower, upper)
    try:
        q = np.array(q0, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError("q0 must be a vector of numbers") from None
    if q.shape[0] != robot.n:
        raise ValueError(f"q0 has {q.shape[0]} values; {robot.name} has {robot.n} joints")
    if not np.all(np.isfinite(q)):
        raise ValueError("q0 contains NaN or infinity; give finite joint values")
    return np.clip(q, lower, upper)


def sampling_box(lower, upper):
    """Finite intervals to draw restarts from: the limits, or a 2 pi wide interval where one is infinite."""
    a = np.where(np.isfinite(lower), lower, np.where(np.isfinite(upper), upper - 2 * np.pi, -np.pi))
    b = np.where(np.isfinite(upper), upper, a + 2 * np.pi)
    return a, b


def midpoint(lower, upper):
    a, b = sampling_box(np.asarray(lower, float), np.asarray(upper, float))
    return (a + b) / 2


def within_limits(q, lower, upper, tol=1e-12) -> bool:
    return all(lo - tol <= x <= hi + tol for x, lo, hi in zip(np.asarray(q, float).tolist(),
                                                            np.asarray(lower, float).tolist(),
                                                            np.asarray(upper, float).tolist()))


# ----------------------------------------------------------------------------
# the solver


class _Best:
    """The best configuration seen so far (smallest position + rotation error)."""

    def __init__(self, q, err, position_only):
        self.position_only = position_only
        self.q, self.err, self.score = q, err, self._score(err)

    def _score(self, err):
        return float(err[0]) if self.position_only else float(err[0] + err[1])

    def offer(self, q, err):
        s = self._score(err)
        if s < self.score:
            self.q, self.err, self.score = np.array(q, dtype=float), np.array(err, dtype=float), s


class _Problem:
    def __init__(self, robot, T, q0, lower, upper, tol, position_only, seed, deadline):
        self.robot, self.T, self.q0, self.tol = robot, T, q0, tol
        self.lower, self.upper = lower, upper
        self.position_only, self.seed, self.deadline = position_only, seed, deadline
        self.iterations = 0
        self.attempts = 0
        self._errors = None
        self._rng = None
        self.seed_given = True

    @property
    def rng(self):
        if self._rng is None:      # made on first use: default_rng costs more than a fast solve
            self._rng = np.random.default_rng(self.seed)
        return self._rng

    def errors(self, q):
        if self._errors is None:
            from .ik_fast import errors_function
            self._errors = errors_function(self.robot)
        return np.array(self._errors(q, self.T), dtype=float).reshape(-1)

    def ok(self, err):
        return bool(err[0] < self.tol and (self.position_only or err[1] < self.tol))

    def random_q(self):
        a, b = sampling_box(self.lower, self.upper)
        return a + (b - a) * self.rng.random(len(a))

    def time_left(self):
        return self.deadline - time.perf_counter()


def solve(robot, target, q0=None, method=IKMethod.AUTO, *, position_only=False, tolerance=DEFAULT_TOLERANCE,
          time_budget=DEFAULT_TIME_BUDGET, max_attempts=None, max_iterations=None, seed=0,
          backend=Backend.AUTO, lower=None, upper=None, regularization=1e-6, damping=None, free=None) -> IKResult:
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
        compiler is found, else CasADi; position-only always uses CasADi).
    lower, upper : (n,) array_like, optional -- joint limits (default: the robot's).
    regularization : float -- ``mu`` of the IPOPT cost's pull toward ``q0``.
    damping : float, optional -- ``dls``: the fixed damping ``lambda`` (default 0.01).
    free : dict, optional -- ``analytic``: ``{joint name: value}`` for joints given rather than solved
        (``q7`` of a 7-DoF arm).

    Returns
    -------
    IKResult
    """
    method = IKMethod.parse(method)
    backend = Backend.parse(backend)
    check_numeric(robot)
    T = check_target(target)
    if free and method is not IKMethod.ANALYTIC:
        raise ValueError("free (joints given rather than solved) goes with method 'analytic'; for the numeric "
                         "methods pin a joint with lower/upper")
    lo, hi = _limits(robot, lower, upper)
    if q0 is None and lower is None and upper is None:
        q_seed = robot._cache[("ik_limits",)][2].copy()
    else:
        q_seed = check_seed(robot, q0, lo, hi)
    for name, v in (("tolerance", tolerance), ("time_budget", time_budget)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    if backend is Backend.C and position_only:
        raise ValueError("backend 'c' solves the full pose; use backend 'casadi' (or 'auto') for position_only")
    if method is not IKMethod.ANALYTIC:
        backend = _pick_backend(robot, backend, position_only)
        _prepare(robot, method, backend, position_only)
    # the clock starts after the one-time builds (CasADi functions, NLPs, the compiled C)
    start = time.perf_counter()
    prob = _Problem(robot, T, q_seed, lo, hi, float(tolerance), bool(position_only), seed, start + float(time_budget))
    prob.seed_given = q0 is not None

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
        best = _run_textbook(prob, method, max_attempts, max_iterations, damping)
    q, err = best.q, best.err
    return IKResult(success=prob.ok(err) and within_limits(q, lo, hi), q=q, position_error=float(err[0]),
                    rotation_error=float(err[1]), iterations=prob.iterations, time_s=time.perf_counter() - start,
                    method=method.value, attempts=prob.attempts)


def _limits(robot, lower, upper):
    if lower is None and upper is None:
        key = ("ik_limits",)
        if key not in robot._cache:
            lo, hi = np.array(robot.lower, dtype=float), np.array(robot.upper, dtype=float)
            robot._cache[key] = (lo, hi, midpoint(lo, hi))
        return robot._cache[key][:2]
    lo = np.array(robot.lower if lower is None else lower, dtype=float).reshape(-1)
    hi = np.array(robot.upper if upper is None else upper, dtype=float).reshape(-1)
    if lo.shape[0] != robot.n or hi.shape[0] != robot.n or np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
        raise ValueError(f"lower and upper need {robot.n} numbers each")
    if np.any(lo > hi):
        raise ValueError("a joint's lower limit is above its upper limit")
    return lo, hi


def _prepare(robot, method, backend, position_only):
    """Build (once per robot; cached) what ``method`` will call."""
    key = ("ik_prepared", method, backend, position_only)
    if robot._cache.get(key):
        return
    from . import ik_fast, ik_nlp
    ik_fast.errors_function(robot)
    if method in (IKMethod.AUTO, IKMethod.LM, IKMethod.IPOPT):
        if backend is Backend.C:
            from .codegen.ik import compiled_ik
            compiled_ik(robot)
        else:
            ik_fast.chunk_function(robot, ik_fast.CHECK_EVERY, position_only)
    if method in (IKMethod.AUTO, IKMethod.IPOPT):
        ik_nlp.nlp_solver(robot, position_only)
        ik_nlp.nearest_solver(robot, position_only)
    if method in (IKMethod.NEWTON, IKMethod.PINV, IKMethod.TRANSPOSE, IKMethod.DLS):
        robot.function("fk")
        robot.function("jacobian", frame="base" if position_only else "body")
    robot._cache[key] = True


def _pick_backend(robot, backend, position_only):
    """``auto``: the compiled C when it builds (a compiler is found), else CasADi; position-only is CasADi."""
    if backend is not Backend.AUTO:
        return backend
    if position_only:
        return Backend.CASADI
    key = ("ik_backend_auto",)
    if key not in robot._cache:
        from .codegen.ik import compiled_ik
        from .codegen import toolchain
        choice = Backend.CASADI
        if toolchain.find_compiler() is not None:
            try:
                compiled_ik(robot)
                choice = Backend.C
            except (RuntimeError, OSError) as exc:
                import warnings
                warnings.warn(f"IK falls back to the CasADi backend: {exc}".splitlines()[0], stacklevel=3)
        robot._cache[key] = choice
    return robot._cache[key]


def _attempt_seeds(prob, max_attempts, first=None):
    """The seed, then random configurations, while time and ``max_attempts`` allow."""
    k = 0
    while max_attempts is None or k < max_attempts:
        if k > 0 and prob.time_left() <= 0:
            return
        prob.attempts += 1
        yield (prob.q0 if first is None else first) if k == 0 else prob.random_q()
        k += 1


# -- the fast path ------------------------------------------------------------


def _run_lm(prob, backend, max_attempts, max_iterations, deadline):
    from . import ik_fast
    iters = int(max_iterations or ik_fast.ATTEMPT_ITERATIONS)
    if backend is Backend.C:
        return _run_lm_c(prob, max_attempts, iters, deadline)
    import casadi as ca
    CHUNK = ik_fast.CHECK_EVERY
    F = ik_fast.chunk_function(prob.robot, CHUNK, prob.position_only)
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
                    return best
                s = best._score(err)
                if s > ik_fast.STALL_RATIO * prev:       # stalled: restart
                    break
                prev = s
    finally:
        prob.deadline = saved
    return best


def _run_lm_c(prob, max_attempts, iters, deadline):
    from .codegen.ik import compiled_ik
    solver = compiled_ik(prob.robot)
    budget = max(deadline - time.perf_counter(), 1e-9)
    status, q, err, it, att = solver(prob.T, prob.q0, prob.lower, prob.upper, prob.tol, iters,
                                2 ** 31 - 1 if max_attempts is None else int(max_attempts), budget,
                                _c_seed(prob.seed))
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
        best = _run_lm(prob, backend if not prob.position_only else Backend.CASADI, 1, 30, math.inf)
    finally:
        prob.q0, prob.attempts = saved_q0, saved_att
    return best


# -- IPOPT --------------------------------------------------------------------


def _run_ipopt(prob, best, max_attempts, mu, backend):
    from .ik_nlp import solve_nearest, solve_nlp
    if best is None:
        best = _Best(prob.q0, prob.errors(prob.q0), prob.position_only)
    for k, x0 in enumerate(_attempt_seeds(prob, max_attempts)):
        if k == 0 and prob.seed_given:
            # from the seed, the nearest-solution program directly: for a seed near a solution
            # it finds the one nearest q0, where least squares may slide to another branch
            q, it = solve_nearest(prob.robot, prob.T, x0, prob.q0, prob.lower, prob.upper,
                                  position_only=prob.position_only)
            prob.iterations += it
            direct = _polish(prob, q, backend)
            best.offer(direct.q, direct.err)
            if prob.ok(direct.err):
                break
        q, it = solve_nlp(prob.robot, prob.T, x0, prob.q0, prob.lower, prob.upper, mu=mu,
                          position_only=prob.position_only)
        prob.iterations += it
        polished = _polish(prob, q, backend)
        if prob.ok(polished.err) and prob.seed_given:
            # stage 2: the solution nearest the seed q0 on the self-motion manifold
            q2, it = solve_nearest(prob.robot, prob.T, polished.q, prob.q0, prob.lower, prob.upper,
                                   position_only=prob.position_only)
            prob.iterations += it
            nearest = _polish(prob, q2, backend)
            if prob.ok(nearest.err):
                polished = nearest
        best.offer(polished.q, polished.err)
        if prob.ok(best.err):
            break
    return best


# -- the textbook iterations ----------------------------------------------------


def _run_textbook(prob, method, max_attempts, max_iterations, damping):
    robot = prob.robot
    fk = robot.function("fk")
    jac = robot.function("jacobian", frame="base" if prob.position_only else "body")
    iters = int(max_iterations or (2000 if method is IKMethod.TRANSPOSE else 100))
    lam = 0.01 if damping is None else float(damping)
    if method is IKMethod.NEWTON:
        m = 3 if prob.position_only else 6
        if robot.n != m:
            raise ValueError(f"newton uses the inverse Jacobian, which needs a square {m}x{m} Jacobian; "
                             f"{robot.name} has {robot.n} joints (use method 'pinv' or 'dls')")
    best = _Best(prob.q0, prob.errors(prob.q0), prob.position_only)
    for x0 in _attempt_seeds(prob, max_attempts):
        x = np.array(x0, dtype=float)
        for _ in range(iters):
            Tq = np.array(fk(x), dtype=float)
            J = np.array(jac(x), dtype=float)
            if prob.position_only:
                e, J = prob.T[0:3, 3] - Tq[0:3, 3], J[0:3, :]
            else:
                e = lie.log_se3(lie.se3_inverse(Tq, NUMPY) @ prob.T).reshape(-1)
            err = prob.errors(x)
            best.offer(x, err)
            if prob.ok(err):
                return best
            prob.iterations += 1
            dq = _textbook_step(method, J, e, lam)
            if dq is None:          # singular Jacobian (newton): this attempt is over
                break
            x = np.clip(x + dq, prob.lower, prob.upper)
            if prob.time_left() <= 0:
                break
    return best


def _textbook_step(method, J, e, lam):
    if method is IKMethod.NEWTON:              # J dq = e
        if np.linalg.cond(J) > 1e12:
            return None
        return np.linalg.solve(J, e)
    if method is IKMethod.PINV:                # dq = J^+ e
        return np.linalg.pinv(J, rcond=1e-10) @ e
    if method is IKMethod.TRANSPOSE:           # dq = alpha J^T e, alpha = <e, JJ^T e> / |JJ^T e|^2 (Buss)
        g = J.T @ e
        Jg = J @ g
        den = float(Jg @ Jg)
        return g * (float(e @ Jg) / den if den > 0 else 0.0)
    # DLS: dq = J^T (J J^T + lambda^2 I)^-1 e
    return J.T @ np.linalg.solve(J @ J.T + lam * lam * np.eye(J.shape[0]), e)


# -- analytic -------------------------------------------------------------------


def _analytic(prob, free):
    """Every closed-form solution (:func:`symkin.ik_closed_form.ik_all`); ``q`` the one nearest
    the seed within the limits (else the nearest of all)."""
    from .ik_closed_form import ik_all
    sols = ik_all(prob.robot, prob.T, free=free, position_only=prob.position_only)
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


__all__ = ["solve", "IKResult", "IKMethod", "Backend", "DEFAULT_TOLERANCE", "DEFAULT_TIME_BUDGET", "check_target"]
