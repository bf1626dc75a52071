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
constraints, a KKT solve ``[H J_f^T; J_f 0] [dv; mu] = [J_t^T W e_t; e_f]`` with ``H = J_t^T W J_t +
lambda I``. The errors and Jacobians of all frames come from one CasADi function: position errors
``p_t - p`` and rotation errors ``log(R_t R^T)`` in world axes, the rows of the ``base``
(LOCAL_WORLD_ALIGNED) Jacobians; it and the group step ``integrate(q, dv)`` are compiled to C once per
robot and set of frames (``backend="auto"``: when a compiler is found; ``"casadi"``: CasADi's virtual
machine) and cached on the robot and on disk (:mod:`symkin.inverse_kinematics.multi_step`), and the
KKT system is one dense LAPACK solve: an iteration on talos (36 DoF, four frames) takes tens of
microseconds (bench/bench_ik_multi.py).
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
from . import multi_step


#: the largest step of one iteration (rad or m per velocity entry)
MAX_STEP = 0.25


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
    w = 1.0 if weights is None or frame not in weights else weights[frame]
    w = np.broadcast_to(np.asarray(w, dtype=float), (6,)).copy() if np.ndim(w) == 0 or np.size(w) == 6 else None
    if w is None or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(f"weights[{frame!r}]: a non-negative number or six of them")
    return w if full else w[:3]


def task_function(robot, frames):
    """CasADi ``(q, T_1..T_k) -> (e, J)``: stacked 6-row errors and base Jacobians of ``frames`` (cached)."""
    key = ("ik", "multi", tuple(frames))
    if key in robot.memo:
        return robot.memo[key]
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
    robot.memo[key] = NumericFunction(f)
    return robot.memo[key]


def group_indices(robot):
    """``(q indices, v indices)`` of the 1-DoF joints (arrays; cached on the robot)."""
    def run():
        iq1, iv1, iq, iv = [], [], 0, 0
        for j in robot.coordinates:
            if not j.multi_dof:
                iq1.append(iq)
                iv1.append(iv)
            iq, iv = iq + j.nq, iv + j.nv
        return np.array(iq1, dtype=int), np.array(iv1, dtype=int)
    return robot.memo.get(("ik", "group_indices"), run)


def solve_targets(robot, targets: dict, q0=None, *, weights=None, fixed=(), tolerance=1e-5, max_iterations=100,
                  damping=1e-6, lower=None, upper=None, restarts=20, time_budget=2.0, seed=0, backend="auto",
                  **unused) -> MultiIKResult:
    """Reach several frame targets at once; see the module docstring."""
    if unused:
        raise ValueError(f"multi-target IK does not take {', '.join(sorted(unused))}")
    if robot.free_parameters:
        raise ValueError(f"parameters without a value: {', '.join(map(str, robot.free_parameters))}")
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
    q = robot.neutral() if q0 is None else floating.check_q(robot, q0, "q0").copy()
    for joint, norm in floating.unit_errors(robot, q):
        raise ValueError(f"q0: the quaternion of joint {joint!r} has norm {norm:.9g}, not 1")
    lo = np.array(robot.lower if lower is None else lower, dtype=float)
    hi = np.array(robot.upper if upper is None else upper, dtype=float)
    one = _one_dof_entries(robot)          # (q index, v index) of 1-DoF joints
    for iq, _ in one:
        q[iq] = min(max(q[iq], lo[iq]), hi[iq])
    q = np.asarray(q, dtype=float)
    frames = list(targets) + fixed
    fk = {name: robot.numeric("fk", link=name) for name in fixed}
    goals, full, wrows = [], [], []
    for name in targets:
        T, is_pose = _target(targets[name], name)
        goals.append(T)
        full.append(is_pose)
        wrows.append(_weights(weights, name, True) * (1.0 if is_pose else np.r_[1, 1, 1, 0, 0, 0]))
    for name in fixed:
        goals.append(np.asarray(fk[name](q), dtype=float))
    nt = len(targets)
    W = np.concatenate(wrows) if wrows else np.zeros(0)
    args_T = [np.asarray(T, dtype=float) for T in goals]
    if backend not in ("auto", "c", "casadi"):
        raise ValueError(f"backend {backend!r}: auto, c or casadi")
    fns = multi_step.functions(robot, frames, MAX_STEP, backend)
    tasks, advance = fns.tasks, fns.advance
    for k, T in enumerate(args_T):
        tasks.set(1 + k, T)
    advance.set(2, lo)
    advance.set(3, hi)
    t0 = time.perf_counter()
    nv = robot.nv
    iq1, iv1 = group_indices(robot)
    lo1, hi1 = lo[iq1], hi[iq1]
    w_sqrt = W ** 0.5
    positive = W > 0
    nf, nt6 = 6 * len(fixed), 6 * nt
    K = np.zeros((nv + nf, nv + nf))          # the KKT matrix of a step with every joint free
    K[nv:, nv:] = -1e-12 * np.eye(nf)
    diag = np.arange(nv)
    rhs = np.zeros(nv + nf)

    def evaluate(q):
        tasks.ins[0][:] = q
        e, J = tasks.run()
        return e[:nt6] * w_sqrt, J[:nt6] * w_sqrt[:, None], e[nt6:].copy(), J[nt6:].copy()

    def solve_masked(et, Jt, ef, Jf, lam, free, given):
        """The LM step with the joints not ``free`` held (their motion ``given``): ``(dv, mu)``. Held
        columns are zeroed, so the KKT matrix keeps its size (preallocated, no reassembly)."""
        some = given_any[0]                    # some joints held (else free is all ones, given zero)
        A = Jt * free if some else Jt
        b = et - Jt @ given if some else et
        H = A.T @ A
        H[diag, diag] += lam
        g = A.T @ b
        if not fixed:
            x = np.linalg.solve(H, g)
            return (x * free + given, None) if some else (x, None)
        C = Jf * free if some else Jf
        K[:nv, :nv] = H
        K[:nv, nv:] = C.T
        K[nv:, :nv] = C
        rhs[:nv] = g
        rhs[nv:] = ef - Jf @ given if some else ef
        try:
            x = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:          # redundant fixed rows
            x = np.linalg.lstsq(K, rhs, rcond=None)[0]
        return (x[:nv] * free + given if some else x[:nv]), x[nv:]

    given_any = [False]
    n1 = len(iv1)

    def descend(q, iterations):
        et, Jt, ef, Jf = evaluate(q)
        it = 0
        free, given = np.ones(nv), np.zeros(nv)
        for it in range(1, max_iterations + 1):
            err_t = np.abs(et[positive] / w_sqrt[positive]).max() if nt else 0.0
            err_f = np.abs(ef).max() if fixed else 0.0
            if err_t < tolerance and err_f < 1e-10:
                break
            lam = damping + 1e-3 * float(et @ et)
            held = np.zeros(n1, dtype=bool)    # the 1-DoF joints this step holds at a limit
            bound = np.zeros(n1)
            for _ in range(4):
                # a joint whose step would cross its limit moves onto it and is held there; the others
                # are solved again with that motion given
                free[iv1] = ~held
                given[iv1] = np.where(held, bound - q[iq1], 0.0)
                given_any[0] = bool(held.any())
                dv, mu = solve_masked(et, Jt, ef, Jf, lam, free, given)
                step = q[iq1] + dv[iv1]
                over = ((step < lo1 - 1e-12) | (step > hi1 + 1e-12)) & ~held
                if not over.any():
                    break
                bound = np.where(over, np.clip(step, lo1, hi1), bound)
                held |= over
            advance.ins[0][:] = q
            advance.ins[1][:] = dv
            q = advance.run()[0].copy()        # capped at MAX_STEP, on the group, within the limits
            et, Jt, ef, Jf = evaluate(q)
        return q, it

    def score(q):
        et, _, ef, _ = evaluate(q)
        return float(np.abs(ef).max()) if fixed else 0.0, float(np.abs(et / np.where(w_sqrt > 0, w_sqrt, 1)).max()) if nt else 0.0

    # the seed, then restarts that draw the joints no fixed frame depends on (arms, torso) within their
    # limits, the others at the seed: a target far from the seed may sit behind a joint limit
    _, J0, _, Jf0 = evaluate(q)
    tied = np.abs(Jf0).max(axis=0) > 0 if fixed else np.zeros(nv, dtype=bool)
    rng = np.random.default_rng(seed)
    seed_q, best, total, attempts = q.copy(), None, 0, 0
    while attempts < max(1, restarts + 1):
        start = seed_q.copy()
        if attempts:
            pick = ~tied[iv1]
            start[iq1[pick]] = rng.uniform(np.maximum(lo1[pick], -np.pi), np.minimum(hi1[pick], np.pi))
        qa, used = descend(start, max_iterations)
        total += used
        attempts += 1
        sf, st = score(qa)
        if best is None or (sf, st) < best[0] or (sf < 1e-10 and st < best[0][1]):
            best = ((sf, st), qa)
        if sf < 1e-10 and st < tolerance:
            break
        if time.perf_counter() - t0 > time_budget:
            break
    q, it = best[1], total
    tasks.ins[0][:] = q
    e = tasks.run()[0].copy()
    errors = {}
    for k, name in enumerate(frames):
        pe = float(np.linalg.norm(e[6 * k:6 * k + 3]))
        re = float(np.linalg.norm(e[6 * k + 3:6 * k + 6])) if (k >= nt or full[k]) else float("nan")
        errors[name] = (pe, re)
    ok = all(p < tolerance and (r != r or r < tolerance) for p, r in errors.values())
    return MultiIKResult(bool(ok), q, errors, it, time.perf_counter() - t0, attempts)


def _one_dof_entries(robot):
    out, iq, iv = [], 0, 0
    for j in robot.coordinates:
        if not j.multi_dof:
            out.append((iq, iv))
        iq, iv = iq + j.nq, iv + j.nv
    return out


def _normalised(robot, q):
    """Quaternions (and ``cos, sin`` pairs) renormalised against round-off drift."""
    from ..joints import unit_parts
    iq = 0
    for j in robot.coordinates:
        if j.multi_dof:
            for a, b in unit_parts(j.type):
                seg = q[iq + a:iq + b]
                q[iq + a:iq + b] = seg / np.linalg.norm(seg)
        iq += j.nq
    return q
