"""Whole-body inverse kinematics with several frame targets: ``symkin.ik(robot, {frame: target, ...},
weights=None, fixed=[frames])``.

* a target is a 4x4 pose (position and orientation) or a 3-vector (position only) of a named frame
  (``robot.link_names``), in the world frame;
* ``fixed`` frames stay where they are at ``q0`` (both feet of a humanoid): equality constraints of
  each step, so they move by round-off only;
* ``weights`` ``{frame: w}`` (a number, or six per-row weights ``[wx, wy, wz, wrx, wry, wrz]``)
  weight the targets against each other (default 1; rotation rows in rad count as metres);
* the configuration moves on its Lie group: each step is a velocity ``dv`` (nv entries) and
  ``q <- integrate(q, dv)``, so a floating base's quaternion stays unit; 1-DoF joints stay within
  their limits (a joint at a limit drops out of the step that would push it past).

A target far from the seed may sit behind a joint limit: after the seed, up to ``restarts`` attempts
draw the joints that no fixed frame depends on (arms, torso) uniformly within their limits (seeded by
``seed``) until one succeeds or ``time_budget`` seconds have passed; the best attempt is returned
(fixed frames first, then the target errors). Each step is capped at ``MAX_STEP`` per entry.

Each iteration is the Levenberg-Marquardt step of the weighted task errors under the linearised
constraints, a KKT solve ``[H J_f^T; J_f -1e-12 I] [dv; mu] = [J_t^T W e_t; e_f]`` with ``H = J_t^T W
J_t + lambda I``, ``lambda = damping + 1e-3 e_t^T W e_t``. A 1-DoF joint that the step, capped at
``MAX_STEP`` per entry, would carry past a limit is put on it and held (its column masked, the others
solved again with that motion given; up to four passes). The errors and Jacobians of all frames come
from one CasADi function: position errors ``p_t - p`` and rotation errors ``log(R_t R^T)`` in world
axes, the rows of the ``base`` (LOCAL_WORLD_ALIGNED) Jacobians (:func:`task_function`); the step moves
on the group (:func:`symkin.inverse_kinematics.multi_step.advance_function`).

``backend="auto"`` (default) runs the whole descent in C, generated and built once per robot and set
of frames (:mod:`symkin.codegen.ik_multi`, handed in through
:func:`symkin.inverse_kinematics.c_solver.multi_solver`; cached on the robot and on disk), falling
back to :class:`NumpyDescent` when no compiler is found; ``"c"`` requires the compiler, ``"casadi"``
runs :class:`NumpyDescent` (the same loop in NumPy on CasADi's virtual machine). Both take the same
iterates to round-off (tests/test_ik_multi.py: 1e-9 on ``q``); the restarts stay here in Python. On
talos with both feet fixed and both hands as pose targets a solve takes about 11 iterations and
under a millisecond in C (bench/bench_ik_multi.py).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import floating, lie
from ..engines import CASADI
from ..kinematics import jacobian as frame_jacobian
from ..kinematics import forward_kinematics
from ..kinematics.sx import chain_sx
from . import c_solver, multi_step


#: the largest step of one iteration (rad or m per velocity entry)
MAX_STEP = 0.25
#: with restarts, an attempt whose error did not fall below STALL_RATIO of its value STALL_EVERY
#: iterations before stops there, so that the next restart comes sooner (bench/bench_ik_multi.py)
STALL_EVERY = 5
STALL_RATIO = 0.8


@dataclass
class MultiIKResult:
    """The outcome of a multi-target solve: ``errors`` per frame ``{frame: (position m, rotation rad)}``."""
    success: bool
    q: np.ndarray
    errors: dict
    iterations: int
    time_s: float
    attempts: int = 1
    method: str = "lm"
    messages: list = field(default_factory=list)

    @property
    def position_error(self) -> float:
        return max((e[0] for e in self.errors.values()), default=0.0)

    @property
    def rotation_error(self) -> float:
        return max((e[1] for e in self.errors.values() if e[1] == e[1]), default=0.0)

    def as_dict(self, robot_name=None) -> dict:
        d = {"success": bool(self.success), "q": [float(v) for v in self.q],
             "position_error": self.position_error, "rotation_error": self.rotation_error,
             "errors": {k: {"position": float(p), "rotation": (None if r != r else float(r))}
                        for k, (p, r) in self.errors.items()},
             "iterations": int(self.iterations), "time_s": float(self.time_s), "method": self.method}
        return {"robot": robot_name, **d} if robot_name is not None else d


def _target(value, frame):
    a = np.asarray(value, dtype=float)
    if a.shape == (3,):
        T = np.eye(4)
        T[:3, 3] = a
        return T, False
    if a.shape == (4, 4):
        from .problem import check_target
        return check_target(a), True
    raise ValueError(f"target of {frame!r}: give a position (3 numbers) or a 4x4 pose, not shape {a.shape}")


def _weights(weights, frame, full):
    if weights is None or frame not in weights:
        return np.ones(6 if full else 3)
    w = np.asarray(weights[frame], dtype=float)
    w = np.full(6, float(w)) if w.ndim == 0 else (w.reshape(6).copy() if w.size == 6 else None)
    if w is None or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(f"weights[{frame!r}]: a non-negative number or six of them")
    return w if full else w[:3]


def task_function(robot, frames):
    """CasADi ``(q, T_1..T_k) -> (e, J)``: stacked 6-row errors and base Jacobians of ``frames`` (cached)."""
    key = ("ik", "multi", tuple(frames))

    def compute():
        chain, s = chain_sx(robot)
        Ts = [ca.SX.sym(f"T{k}", 4, 4) for k in range(len(frames))]
        errs, jacs = [], []
        for name, Tt in zip(frames, Ts):
            T = forward_kinematics(chain, s.q, name)
            R, p = T[0:3, 0:3], T[0:3, 3]
            errs += [Tt[0:3, 3] - p, lie.log_so3(Tt[0:3, 0:3] @ R.T, CASADI)]
            jacs.append(frame_jacobian(chain, s.q, "base", name))
        args = [s.q] + Ts + ([s.p] if s.has_p else [])
        f = ca.Function(f"{robot.name}_ik_tasks", args, ca.cse([ca.vertcat(*errs), ca.vertcat(*jacs)]))
        from ..functions import NumericFunction
        return NumericFunction(f)
    return robot.memo.get(key, compute)


def group_indices(robot):
    """``(q indices, v indices)`` of the 1-DoF joints (arrays; cached on the robot)."""
    return _layout(robot)[:2]


def _layout(robot):
    """``(iq1, iv1, lower, upper, units)``: the q and v indices of the 1-DoF joints, the limits (nq),
    and ``(joint name, start, stop)`` of every unit part of ``q`` (quaternions, ``cos, sin`` pairs);
    cached on the robot (a solve then reads no joint property)."""
    def run():
        from ..joints import unit_parts
        iq1, iv1, units, iq, iv = [], [], [], 0, 0
        for j in robot.coordinates:
            if j.multi_dof:
                units += [(j.name, iq + a, iq + b) for a, b in unit_parts(j.type)]
            else:
                iq1.append(iq)
                iv1.append(iv)
            iq, iv = iq + j.nq, iv + j.nv
        return (np.array(iq1, dtype=int), np.array(iv1, dtype=int), np.array(robot.lower, dtype=float),
                np.array(robot.upper, dtype=float), tuple(units))
    return robot.memo.get(("ik", "group_indices"), run)


def solve_targets(robot, targets: dict, q0=None, *, weights=None, fixed=(), tolerance=1e-5, max_iterations=100,
                  damping=1e-6, lower=None, upper=None, restarts=20, time_budget=2.0, seed=0, backend="auto",
                  **unused) -> MultiIKResult:
    """Reach several frame targets at once; see the module docstring."""
    if unused:
        raise ValueError(f"multi-target IK does not take {', '.join(sorted(unused))}")
    if robot.free_parameters:
        raise ValueError(f"parameters without a value: {', '.join(map(str, robot.free_parameters))}")
    if backend not in ("auto", "c", "casadi"):
        raise ValueError(f"backend {backend!r}: auto, c or casadi")
    fixed = list(fixed or [])
    if not targets and not fixed:
        raise ValueError("give at least one target frame")
    for name in list(targets) + fixed:
        robot.link(name)
    both = set(targets) & set(fixed)
    if both:
        raise ValueError(f"frame {sorted(both)[0]!r} is both a target and fixed")
    if weights:
        for k in weights:
            if k not in targets:
                raise ValueError(f"weights: {k!r} is not a target frame")
    iq1, iv1, lo, hi, units = _layout(robot)
    q = robot.neutral() if q0 is None else np.array(q0, dtype=float).reshape(-1)
    if q.size != lo.size:
        floating.check_q(robot, q, "q0")      # raises: the size, with nq and nv
    for joint, a, b in units:
        norm = float(np.linalg.norm(q[a:b]))
        if not abs(norm - 1.0) <= 1e-6:
            raise ValueError(f"q0: the quaternion of joint {joint!r} has norm {norm:.9g}, not 1")
    lo = lo.copy() if lower is None else np.array(lower, dtype=float)
    hi = hi.copy() if upper is None else np.array(upper, dtype=float)
    q[iq1] = np.minimum(np.maximum(q[iq1], lo[iq1]), hi[iq1])
    frames = list(targets) + fixed
    goals, full, wrows = [], [], []
    for name in targets:
        T, is_pose = _target(targets[name], name)
        goals.append(T)
        full.append(is_pose)
        wrows.append(_weights(weights, name, True) * (1.0 if is_pose else np.r_[1, 1, 1, 0, 0, 0]))
    for name in fixed:
        goals.append(np.asarray(robot.numeric("fk", link=name)(q), dtype=float))
    nt = len(targets)
    w_sqrt = np.concatenate(wrows) ** 0.5 if wrows else np.zeros(0)
    solver = _compiled(robot, list(targets), fixed, backend)
    if solver is None:
        solver = NumpyDescent(robot, frames, nt, MAX_STEP)
    solver.set_problem(goals, w_sqrt, lo, hi)
    t0 = time.perf_counter()                  # the time budget starts once the functions are built

    # the seed, then restarts that draw the joints no fixed frame depends on (arms, torso) within their
    # limits, the others at the seed: a target far from the seed may sit behind a joint limit
    seed_q, best, total, attempts, rng, pick = q.copy(), None, 0, 0, None, None
    stall = (STALL_EVERY, STALL_RATIO) if restarts > 0 else (0, 1.0)
    while attempts < max(1, restarts + 1):
        start = seed_q.copy()
        if attempts:
            if rng is None:
                Jf0 = solver.tasks(seed_q)[1][6 * nt:]
                pick = ~(np.abs(Jf0).max(axis=0) > 0 if fixed else np.zeros(robot.nv, dtype=bool))[iv1]
                rng = np.random.default_rng(seed)
            start[iq1[pick]] = rng.uniform(np.maximum(lo[iq1][pick], -np.pi), np.minimum(hi[iq1][pick], np.pi))
        status, qa, used, (sf, st) = solver.descend(start, tolerance, max_iterations, damping, *stall)
        if status != 0:                       # a singular KKT matrix in C: NumPy's least squares
            solver = NumpyDescent(robot, frames, nt, MAX_STEP)
            solver.set_problem(goals, w_sqrt, lo, hi)
            status, qa, used, (sf, st) = solver.descend(start, tolerance, max_iterations, damping, *stall)
        total += used
        attempts += 1
        if best is None or (sf, st) < best[0] or (sf < 1e-10 and st < best[0][1]):
            best = ((sf, st), qa)
        if sf < 1e-10 and st < tolerance:
            break
        if time.perf_counter() - t0 > time_budget:
            break
    q, it = best[1], total
    norms = np.sqrt((solver.tasks(q)[0].reshape(-1, 3) ** 2).sum(axis=1)).tolist()
    errors = {name: (norms[2 * k], norms[2 * k + 1] if (k >= nt or full[k]) else float("nan"))
              for k, name in enumerate(frames)}
    ok = all(p < tolerance and (r != r or r < tolerance) for p, r in errors.values())
    return MultiIKResult(bool(ok), q, errors, it, time.perf_counter() - t0, attempts)


def _compiled(robot, targets, fixed, backend):
    """The compiled descent (:func:`symkin.inverse_kinematics.c_solver.multi_solver`) for ``backend``
    ``"c"`` (or an error) and ``"auto"`` (``None`` when there is no compiler or it does not build)."""
    if backend == "casadi":
        return None
    try:
        return c_solver.multi_solver(robot, targets, fixed, MAX_STEP)
    except (RuntimeError, OSError):
        if backend == "c":
            raise
        return None


class NumpyDescent:
    """The descent in NumPy on CasADi's virtual machine (``backend="casadi"``, or no C compiler): the
    same interface and iterates as the compiled one (:mod:`symkin.codegen.ik_multi`)."""

    def __init__(self, robot, frames, nt, max_step):
        fns = multi_step.functions(robot, frames, max_step)
        self._tasks, self._advance = fns.tasks, fns.advance
        self.nv, self.nt6, self.nf = robot.nv, 6 * nt, 6 * (len(frames) - nt)
        self.iq1, self.iv1 = group_indices(robot)
        self.max_step = max_step

    def set_problem(self, goals, w_sqrt, lower, upper):
        for k, T in enumerate(goals):
            self._tasks.set(1 + k, T)
        self._advance.set(2, lower)
        self._advance.set(3, upper)
        self.w_sqrt, self.lo1, self.hi1 = w_sqrt, lower[self.iq1], upper[self.iq1]

    def tasks(self, q):
        self._tasks.ins[0][:] = q
        e, J = self._tasks.run()
        return e.copy(), J.copy()

    def _evaluate(self, q):
        nt6, w = self.nt6, self.w_sqrt
        self._tasks.ins[0][:] = q
        e, J = self._tasks.run()
        return e[:nt6] * w, J[:nt6] * w[:, None], e[nt6:].copy(), J[nt6:].copy()

    def _solve(self, et, Jt, ef, Jf, lam, free, given, some):
        """The LM step with the joints not ``free`` held (their motion ``given``); held columns are
        zeroed, so the KKT matrix keeps its size."""
        nv = self.nv
        A = Jt * free if some else Jt
        b = et - Jt @ given if some else et
        H = A.T @ A
        H[np.arange(nv), np.arange(nv)] += lam
        g = A.T @ b
        if not self.nf:
            x = np.linalg.solve(H, g)
            return x * free + given if some else x
        C = Jf * free if some else Jf
        K = np.zeros((nv + self.nf, nv + self.nf))
        K[nv:, nv:] = -1e-12 * np.eye(self.nf)
        K[:nv, :nv] = H
        K[:nv, nv:] = C.T
        K[nv:, :nv] = C
        rhs = np.concatenate([g, ef - Jf @ given if some else ef])
        try:
            x = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:          # redundant fixed rows
            x = np.linalg.lstsq(K, rhs, rcond=None)[0]
        return x[:nv] * free + given if some else x[:nv]

    def descend(self, q, tolerance, max_iterations, damping, check_every=0, stall_ratio=1.0):
        """``(0, q, iterations, (max |fixed-frame error|, max |target error|))`` from ``q``; every
        ``check_every`` iterations (0: never) an attempt whose error ``max(target, fixed)`` is not below
        ``stall_ratio`` times its value at the last check stops there."""
        iq1, iv1, lo1, hi1, w = self.iq1, self.iv1, self.lo1, self.hi1, self.w_sqrt
        positive = w > 0
        et, Jt, ef, Jf = self._evaluate(q)
        it, last = 0, None
        free, given = np.ones(self.nv), np.zeros(self.nv)
        for it in range(1, max_iterations + 1):
            err_t = np.abs(et[positive] / w[positive]).max() if positive.any() else 0.0
            err_f = np.abs(ef).max() if self.nf else 0.0
            if err_t < tolerance and err_f < 1e-10:
                break
            now = max(err_t, err_f)
            last = now if last is None else last
            if check_every > 0 and it > 1 and (it - 1) % check_every == 0:
                if not now < stall_ratio * last:
                    break
                last = now
            lam = damping + 1e-3 * float(et @ et)
            held = np.zeros(len(iq1), dtype=bool)    # the 1-DoF joints this step holds at a limit
            bound = np.zeros(len(iq1))
            for _ in range(4):
                # a joint whose step would cross its limit moves onto it and is held there; the others
                # are solved again with that motion given
                free[iv1] = ~held
                given[iv1] = np.where(held, bound - q[iq1], 0.0)
                dv = self._solve(et, Jt, ef, Jf, lam, free, given, bool(held.any()))
                step = q[iq1] + dv[iv1] * min(1.0, self.max_step / max(float(np.abs(dv).max()), 1e-300))
                over = ((step < lo1 - 1e-12) | (step > hi1 + 1e-12)) & ~held
                if not over.any():
                    break
                bound = np.where(over, np.clip(step, lo1, hi1), bound)
                held |= over
            self._advance.ins[0][:] = q
            self._advance.ins[1][:] = dv
            q = self._advance.run()[0].copy()        # capped at MAX_STEP, on the group, within the limits
            et, Jt, ef, Jf = self._evaluate(q)
        sf = float(np.abs(ef).max()) if self.nf else 0.0
        st = float(np.abs(et / np.where(w > 0, w, 1)).max()) if self.nt6 else 0.0
        return 0, q, it, (sf, st)
