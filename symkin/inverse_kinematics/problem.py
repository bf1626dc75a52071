"""The pieces every IK solver shares: methods and backends, the result type, input checks, limits,
the best configuration seen and the problem being solved (seed, restarts, errors, deadline)."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..choices import Choice
from ..joints import sampling_box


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
    hint: str = ""                   # out of reach in full: why, and which task components the arm meets
    solutions: list = field(default_factory=list)   # analytic: every branch
    messages: list = field(default_factory=list)    # what the solver libraries printed (CasADi, IPOPT)

    def as_dict(self, robot_name=None) -> dict:
        d = {"success": bool(self.success), "q": [float(v) for v in self.q],
             "position_error": float(self.position_error), "rotation_error": float(self.rotation_error),
             "iterations": int(self.iterations), "time_s": float(self.time_s), "method": self.method}
        if self.hint:
            d["hint"] = self.hint
        if robot_name is not None:
            d = {"robot": robot_name, **d}
        return d


DEFAULT_TOLERANCE = 1e-5
#: targets farther than this [m] are refused: squared errors of 1e154 m would overflow to infinity
MAX_TARGET_DISTANCE = 1e6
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
    if max(abs(x), abs(y), abs(z)) > MAX_TARGET_DISTANCE:
        raise ValueError(f"the IK target's position is more than {MAX_TARGET_DISTANCE:g} m from the origin; "
                         f"no arm reaches it (and its errors would overflow)")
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


def midpoint(lower, upper):
    a, b = sampling_box(np.asarray(lower, float), np.asarray(upper, float))
    return (a + b) / 2


def wrap_continuous(robot, q, lower=None, upper=None) -> np.ndarray:
    """``q`` with every revolute joint whose limits are both infinite (a continuous joint) wrapped
    into (-pi, pi]; the other joints unchanged. ``lower``, ``upper``: the limits of the solve
    (default: the robot's)."""
    if lower is None and upper is None:
        wrap = robot.memo.get(("ik", "continuous"), lambda: _continuous(robot, robot.lower, robot.upper))
    else:
        wrap = _continuous(robot, robot.lower if lower is None else lower, robot.upper if upper is None else upper)
    if not wrap:
        return q
    q = np.array(q, dtype=float)
    for i in wrap:
        y = math.remainder(q[i], 2 * math.pi)
        q[i] = math.pi if y <= -math.pi else y
    return q


def _continuous(robot, lower, upper):
    return tuple(i for i, (j, lo, hi) in enumerate(zip(robot.coordinates, lower, upper))
                 if j.type.value == "revolute" and math.isinf(lo) and math.isinf(hi))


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
        self.mask = None            # task components (6 bools; symkin.inverse_kinematics.task), None: the pose
        self._errors = None
        self._rng = None
        self.seed_given = True
        self.messages = []          # lines the solver libraries printed

    @property
    def rng(self):
        if self._rng is None:      # made on first use: default_rng costs more than a fast solve
            self._rng = np.random.default_rng(self.seed)
        return self._rng

    def errors(self, q):
        if self._errors is None:
            from .compiled import errors_function
            self._errors = errors_function(self.robot, self.mask)
        return np.array(self._errors(q, self.T), dtype=float).reshape(-1)

    def ok(self, err):
        return bool(err[0] < self.tol and (self.position_only or err[1] < self.tol))

    def random_q(self):
        a, b = sampling_box(self.lower, self.upper)
        return a + (b - a) * self.rng.random(len(a))

    def time_left(self):
        return self.deadline - time.perf_counter()


def _attempt_seeds(prob, max_attempts, first=None):
    """The seed, then random configurations, while time and ``max_attempts`` allow."""
    k = 0
    while max_attempts is None or k < max_attempts:
        if k > 0 and prob.time_left() <= 0:
            return
        prob.attempts += 1
        yield (prob.q0 if first is None else first) if k == 0 else prob.random_q()
        k += 1
