"""Closed-form inverse kinematics from the geometry of the joint axes: every solution.

``symkin.ik_all(robot, T)`` (:func:`ik_all`) returns all joint vectors with
``T_world_tool(q) = T`` for the arm families whose structure admits a closed form. The
family is read off the screw axes (``robot.screw_axes("space", numeric=True)``: a unit axis
``w_i`` and a point ``p_i`` per revolute joint, a direction per prismatic one), never
from the robot's name:

* **spherical wrist** (Pieper): the last three axes meet in a point ``c`` (PUMA 560, Kinova
  Jaco, Stanford arm). ``E4 E5 E6`` fix ``c``, so the first three joints place it:
  ``E1 E2 E3 c = g c`` (with ``g = T M^-1``), then ``Rot4 Rot5 Rot6 = (Rot1 Rot2 Rot3)^T R_g``
  (SP2, then SP1). The first three joints are solved by the first rule that applies:
  axes 2 and 3 parallel (SP4 for joint 1, then the planar elbow: SP3, SP1 -- the textbook
  PUMA), axes 1 and 2 parallel (SP4, SP3, SP1), axes 1 and 2 meet (SP3 or a quadratic for a
  prismatic joint 3, then SP2 -- the Stanford arm), axes 2 and 3 meet (SP3, SP2). Up to 8
  solutions.
* **three parallel axes** (UR3/5/10): axes 2, 3, 4 parallel (direction ``h``), axes 5 and 6
  meet in ``c``. ``h . (E1^-1 g c) = h . c`` gives joint 1 (SP4), ``h . Rot5 w6 = h . Rot1^T R_g w6``
  joint 5 (SP4), then joint 6 and ``phi = q2 + q3 + q4`` (SP1) and the planar 2R of joints 2, 3
  (SP3, SP1). Up to 8.
* the **mirrored** chains (the first three axes meet, or axes 3, 4, 5 parallel with 1, 2 meeting):
  the chain is inverted, ``g^-1 = E6^-1 ... E1^-1``, and solved as above.
* **planar** arms and the SCARA: every revolute axis parallel (``h``), at most one prismatic joint
  along ``h``; 2 or 3 revolute joints (planar 2R, 3R, SCARA RRPR). Up to 2.
* a **3-joint positioning arm** (a non-planar 3R/RRP): the tool point by the rules above. Up to 4.
* **7-DoF arms with one joint given** (``free={"q7": value}``): the given joint is folded into the
  chain and the remaining 6 joints solved as above (the Panda with ``q7`` given has a spherical
  shoulder, axes 1-3 meet: the mirrored case).

Every other arm raises :class:`NoClosedFormError` naming the axes that do not meet or are not
parallel, and pointing at the numeric ``symkin.ik(..., method="auto")``.

The solution steps are the subproblems of :mod:`.subproblems`, written once against a backend
(:class:`~.backend.Backend`): floats here (:mod:`.float_backend`), SymPy for the textbook
derivation (:mod:`.sympy_backend`, printed by :mod:`symkin.report.ik_derivation`), C for
``symkin export --functions ik_all`` (:mod:`.c_backend`, :mod:`symkin.codegen.ik_all`).

Each candidate is checked by the robot's forward kinematics and polished by up to
:data:`POLISH_STEPS` Newton steps (the geometry of a URDF is parallel/concurrent only to its
rounding); candidates that miss the target by more than ``tolerance`` are dropped. Revolute
angles are wrapped into ``(-pi, pi]``; where that value is outside the joint's limits but
``value +- 2 pi`` is inside, that one is reported. ``within_limits`` flags each solution
(``within_limits=True`` keeps only those). Duplicates (within :data:`DUPLICATE_TOL`) are merged.
Singular targets: where a subproblem has a continuum of solutions the representative is
returned and its ``notes`` say which sum is fixed and which split was chosen: a point on a joint
axis (that joint 0); the wrist singularity ``q5 = 0`` of a spherical wrist (``q4 = 0``, only
``q4 +- q6`` fixed) and of three parallel axes (only ``q2 + q3 + q4 +- q6`` fixed, and the split moves
the wrist point: ``q6 = 0`` where the elbow then reaches, else the ``q6`` nearest 0 with which it
does -- :func:`.steps._wrist_splits`). Near the wrist singularity every regular branch is returned
(``q5`` and the SP1 projections from cross products, :func:`.subproblems.unit_discriminant`). Where two
branches meet (the elbow stretched) the single solution is returned, noted as well.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...errors import SpecError
from .float_backend import FloatBackend
from .geometry import NoClosedFormError  # noqa: F401  (re-exported: the error of ik_all)
from .geometry import (DEFAULT_TOLERANCE, DUPLICATE_TOL, POLISH_STEPS, Plan, TWO_PI, _angle, _point_line_distance, arm_size,
                       chain_axes, detect, reduce_chain, reduce_target, reduced_target)

from .steps import constants, run
from .subproblems import matmul, matvec, sub, transpose
from ...suggest import did_you_mean


# ----------------------------------------------------------------------------
# the analysis of one robot (cached) and the numeric solver


@dataclass
class Analysis:
    """A robot's closed form for a set of given joints: what :func:`ik_all` runs."""
    robot_name: str
    n: int
    free: tuple                     # indices of the given joints
    axes: list                      # the reduced chain (floats) for the reference values of the free joints
    p_M: tuple
    R_M: tuple
    L: float
    plan: Plan
    constants: object               # the plan's constants (floats)
    static: bool                    # the reduced axes do not depend on the free values (given joints first/last)
    full_axes: list                 # every joint's axis (floats)
    deviation: float = 0.0          # how far the geometry is from the exact structure (m or rad)

    @property
    def family(self) -> str:
        return self.plan.family + (" (inverted chain)" if self.plan.inverted else "")


def free_indices(robot, free):
    if not free:
        return {}
    if not isinstance(free, dict):
        raise SpecError("free must map joint names to values, e.g. free={'q7': 0.3}")
    names = robot.joint_names
    out = {}
    for name, value in free.items():
        if name not in names:
            raise SpecError(f"free: {robot.name} has no joint {name!r}{did_you_mean(name, names)} "
                            f"(joints: {', '.join(names)})")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise SpecError(f"free: the value of {name!r} must be a number, got {value!r}") from None
        if not math.isfinite(v):
            raise SpecError(f"free: the value of {name!r} must be a finite number, got {value!r}")
        out[names.index(name)] = v
    return out


def _is_static(axes, free_idx):
    """The given joints are a prefix and/or a suffix of the chain: the reduced axes stay put."""
    idx = [a.index for a in axes]
    k = 0
    while k < len(idx) and idx[k] in free_idx:
        k += 1
    m = len(idx)
    while m > k and idx[m - 1] in free_idx:
        m -= 1
    return not any(i in free_idx for i in idx[k:m])


def analyze(robot, free=None) -> Analysis:
    """The closed form of ``robot`` with the joints in ``free`` given (their values only matter
    when a given joint sits inside the chain); cached per set of given joints."""
    from ..compiled import check_numeric
    check_numeric(robot)
    free_idx = free_indices(robot, free)
    axes, (R_M, p_M) = chain_axes(robot)
    static = _is_static(axes, free_idx)
    if not static:        # a given joint inside the chain moves the axes after it: analysed per call
        return _analysis(robot, free_idx, axes, R_M, p_M, static)
    return robot.memo.get(("ik", "closed_form", tuple(sorted(free_idx))),
                          lambda: _analysis(robot, free_idx, axes, R_M, p_M, static))


def _analysis(robot, free_idx, axes, R_M, p_M, static) -> Analysis:
    L = arm_size(axes, p_M)
    reduced, _, _ = reduce_chain(axes, free_idx if not static else {i: 0.0 for i in free_idx})
    given = f" with {', '.join(robot.joint_names[i] for i in sorted(free_idx))} given" if free_idx else ""
    try:
        plan = detect(reduced, p_M, L, name=f"{robot.name}{given}")
    except NoClosedFormError as exc:
        msg, tail = str(exc), "; use method='auto' (numeric IK)"
        alt = _other_choices(robot, axes, free_idx, p_M, L)
        if alt and msg.endswith(tail):
            msg = msg[:-len(tail)] + f"; with {alt} given instead there is one" + tail
        raise NoClosedFormError(msg) from None
    K = constants(plan, reduced, p_M, L)
    return Analysis(robot.name, robot.n, tuple(sorted(free_idx)), reduced, p_M, R_M, L, plan, K, static,
                    axes, _deviation(plan, K))


def _other_choices(robot, axes, free_idx, p_M, L):
    """The joints of a 7-joint arm with one joint given whose value, given instead, leaves a
    closed form (``"q1 or q7"``; a joint inside the chain tried at a generic value, 0.4 rad), or ``""``."""
    if len(free_idx) != 1 or robot.n != 7:
        return ""
    ok = []
    for i in range(robot.n):
        if i in free_idx:
            continue
        try:
            detect(reduce_chain(axes, {i: 0.4})[0], p_M, L)
            ok.append(robot.joint_names[i])
        except NoClosedFormError:
            pass
    return " or ".join(ok)


def _deviation(plan, K):
    """The largest residual of the structure the plan assumes (0 for exact geometry)."""
    a = K.axes
    devs = [0.0]
    if plan.family == "spherical wrist":
        devs += [_point_line_distance(K.center, x) for x in a[3:6]]
    elif plan.family == "three parallel axes":
        devs += [_angle(a[1], x) for x in a[2:4]] + [_point_line_distance(K.center, x) for x in a[4:6]]
    elif plan.family == "planar":
        devs += [_angle(K.revolute[0], x) for x in K.revolute[1:]]
    if plan.rule in ("bc_parallel",):
        devs.append(_angle(a[1], a[2]))
    elif plan.rule == "ab_parallel":
        devs.append(_angle(a[0], a[1]))
    elif plan.rule == "ab_meet":
        devs += [_point_line_distance(K.o, x) for x in a[0:2]]
    elif plan.rule == "bc_meet":
        devs += [_point_line_distance(K.o, x) for x in a[1:3]]
    return max(devs)


@dataclass
class IKSolutions:
    """Every closed-form solution of one target.

    ``solutions``: (k, n) joint vectors (given joints included); ``within_limits``, ``notes``
    (singularities, meeting branches), ``position_errors`` [m] and ``rotation_errors`` [rad]
    per solution. Iterating, ``len`` and indexing go over ``solutions``.
    """
    robot: str
    solutions: np.ndarray
    within_limits: list
    notes: list
    position_errors: np.ndarray
    rotation_errors: np.ndarray
    family: str
    time_s: float
    candidates: int = 0             # what the closed form produced before the FK check and merging

    @property
    def count(self) -> int:
        return int(self.solutions.shape[0])

    @property
    def singular(self) -> list:
        return [bool(n) for n in self.notes]

    def __len__(self):
        return self.count

    def __iter__(self):
        return iter(self.solutions)

    def __getitem__(self, i):
        return self.solutions[i]

    def as_dict(self, robot_name=None) -> dict:
        return {"robot": robot_name or self.robot, "solutions": [[float(v) for v in q] for q in self.solutions],
                "within_limits": [bool(b) for b in self.within_limits], "count": self.count,
                "time_s": float(self.time_s), "family": self.family, "notes": [list(n) for n in self.notes]}


def _wrap(x: float) -> float:
    """Into (-pi, pi]."""
    y = math.remainder(x, TWO_PI)
    return math.pi if y <= -math.pi else y


def representative(q, revolute, lower, upper):
    """Revolute angles wrapped into (-pi, pi], or shifted by a multiple of 2 pi into the limits."""
    out = list(q)
    for i, rev in enumerate(revolute):
        if not rev:
            continue
        x = _wrap(out[i])
        lo, hi = lower[i], upper[i]
        if not (lo - 1e-12 <= x <= hi + 1e-12):
            for k in (1, -1, 2, -2, 3, -3):
                y = x + k * TWO_PI
                if lo - 1e-12 <= y <= hi + 1e-12:
                    x = y
                    break
        out[i] = x
    return out


def same_solution(a, b, revolute, tol=DUPLICATE_TOL) -> bool:
    for x, y, rev in zip(a, b, revolute):
        d = math.remainder(x - y, TWO_PI) if rev else x - y
        if abs(d) > tol:
            return False
    return True


#: candidates checked by one call of the mapped forward kinematics
_BATCH = 8


def _mapped_function(robot, quantity, **options):
    """The robot's ``quantity`` function (with ``options``) mapped over :data:`_BATCH` configurations: one
    CasADi call per block of candidates, cached on the robot."""
    def compute():
        from ...functions import NumericFunction
        return NumericFunction(robot.function(quantity, **options).map(_BATCH), matrix=True)
    return robot.memo.get(("ik", "closed_form_map", quantity, tuple(sorted(options.items()))), compute)


def _fk_batch(robot):
    """``fk`` mapped over :data:`_BATCH` configurations."""
    return _mapped_function(robot, "fk")


def _jacobian_batch(robot, frame):
    """The ``frame`` Jacobian mapped over :data:`_BATCH` configurations."""
    return _mapped_function(robot, "jacobian", frame=frame)


def _errors(T_q, T):
    """Position [m] and rotation [rad] errors of poses ``T_q`` (k, 4, 4) against ``T``."""
    pe = np.linalg.norm(T_q[:, :3, 3] - T[:3, 3], axis=1)
    Rd = np.einsum("kji,jl->kil", T_q[:, :3, :3], T[:3, :3])
    c = np.clip((np.trace(Rd, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    v = np.stack([Rd[:, 2, 1] - Rd[:, 1, 2], Rd[:, 0, 2] - Rd[:, 2, 0], Rd[:, 1, 0] - Rd[:, 0, 1]], axis=1)
    return pe, np.arctan2(np.linalg.norm(v, axis=1) / 2, c)


def _least_squares(A, b, rcond=1e-12):
    """The minimum-norm least-squares solution of ``A[k] x = b[k]`` for every ``k`` (``A`` (k, m, s),
    ``b`` (k, m)): one batched SVD, singular values at most ``rcond`` times the largest of their
    matrix taken as zero -- what ``np.linalg.lstsq(A[k], b[k], rcond=rcond)`` computes row by row."""
    U, S, Vt = np.linalg.svd(A, full_matrices=False)
    keep = S > rcond * S[:, :1]
    inv = np.where(keep, 1.0 / np.where(keep, S, 1.0), 0.0)
    return np.einsum("kji,kj->ki", Vt, inv * np.einsum("kji,kj->ki", U, b))


def _hat(w):
    """(k, 3, 3) skew matrices of the rows of ``w`` (k, 3)."""
    z = np.zeros(len(w))
    return np.stack([np.stack([z, -w[:, 2], w[:, 1]], 1), np.stack([w[:, 2], z, -w[:, 0]], 1),
                     np.stack([-w[:, 1], w[:, 0], z], 1)], 1)


def _log_se3_batch(T):
    """:func:`symkin.lie.log_se3` of each pose of ``T`` (k, 4, 4): the twists ``[v; w] theta`` (k, 6),
    every branch (``theta`` near 0, near pi, generic) as there, selected per row."""
    R, p = T[:, :3, :3], T[:, :3, 3]
    d = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1)
    s = np.sqrt(np.sum(d * d, axis=1)) / 2
    c = (R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2] - 1) / 2
    th = np.arctan2(s, c)
    small = th < 1e-6
    generic = d * (th / (2 * np.sin(np.where(small, 1.0, th))))[:, None]
    B = (R + np.transpose(R, (0, 2, 1))) / 2 - c[:, None, None] * np.eye(3)
    cols = B / np.fmax(np.sqrt(np.sum(B * B, axis=1)), 1e-300)[:, None, :]
    k = np.where((B[:, 0, 0] >= B[:, 1, 1]) & (B[:, 0, 0] >= B[:, 2, 2]), 0, np.where(B[:, 1, 1] >= B[:, 2, 2], 1, 2))
    pick = cols[np.arange(len(T)), :, k]
    pick = np.where((np.sum(pick * d, axis=1) < 0)[:, None], -pick, pick)
    w = np.where(small[:, None], d * (0.5 + th * th / 12)[:, None],
                 np.where((th >= math.pi - 1e-3)[:, None], pick * th[:, None], generic))
    th2 = np.sum(w * w, axis=1)
    t = np.sqrt(th2)
    near0 = t < 1e-3
    ts = np.where(near0, 1.0, t)
    c2 = np.where(near0, 1 / 12 + th2 / 720 + th2 * th2 / 30240,
                  (1 - (ts / 2) * np.cos(ts / 2) / np.sin(ts / 2)) / (ts * ts))
    W = _hat(w)
    Wp = np.einsum("kij,kj->ki", W, p)
    v = p - Wp / 2 + c2[:, None] * np.einsum("kij,kj->ki", W, Wp)
    return np.concatenate([v, w], axis=1)


def _joints(robot):
    """``(n, revolute, lower, upper)`` of ``robot``'s coordinates (cached on the robot: every solve reads
    them, and the model recomputes each from its joints when asked)."""
    return robot.memo.get(("ik", "closed_form_joints"), lambda: (
        robot.n, [j.type.value != "prismatic" for j in robot.coordinates], list(robot.lower), list(robot.upper)))


class _Verifier:
    """Forward kinematics, errors and Newton polishing with the robot's own (CasADi) functions."""

    def __init__(self, robot, T, position_only, free_idx, n):
        self.robot = robot
        self.n = n
        self.T = T
        self.position_only = position_only
        self.solve_idx = [i for i in range(n) if i not in free_idx]

    def fk(self, Q):
        """``T(q)`` of each row of ``Q`` (k, n), as (k, 4, 4)."""
        return self._mapped(_fk_batch(self.robot), Q, (4, 4))

    def jacobians(self, Q, frame):
        """The ``frame`` Jacobian (6, n) of each row of ``Q`` (k, n), as (k, 6, n)."""
        return self._mapped(_jacobian_batch(self.robot, frame), Q, (6, self.n))

    def _mapped(self, f, Q, shape):
        """``f`` (a function mapped over :data:`_BATCH` columns, each result of ``shape``) of each row of
        ``Q``, :data:`_BATCH` rows a call (the last block padded with zeros), as (k, *shape)."""
        out = []
        for k in range(0, len(Q), _BATCH):
            block = np.zeros((_BATCH, self.n))
            part = Q[k:k + _BATCH]
            block[:len(part)] = part
            M = f(block.T)
            out.append(M.reshape(shape[0], _BATCH, shape[1]).transpose(1, 0, 2)[:len(part)])
        return np.concatenate(out) if out else np.zeros((0, *shape))

    def errors(self, Q):
        T_q = self.fk(Q)
        pe, re = _errors(T_q, self.T)
        return T_q, pe, re

    def good(self, pe, re, tol):
        return pe < tol if self.position_only else max(pe, re) < tol

    def polish(self, Q, T_q, pe, re, tol):
        """Up to :data:`POLISH_STEPS` Newton steps from each row of ``Q`` (whose poses ``T_q`` and
        errors ``pe``, ``re`` are known), all rows together: one mapped FK call and one Jacobian
        batch per step (the best iterate of each row is kept: near a singular configuration an early
        step may raise the error); returns ``[(q, position error, rotation error), ...]``."""
        if self.position_only:
            frame, rows = "base", slice(0, 3)
        else:
            frame, rows = "body", slice(0, 6)
        Q = np.array(Q, dtype=float).reshape(-1, self.n)
        T_q, pe, re = list(T_q), [float(x) for x in pe], [float(x) for x in re]
        best = [(self._score(pe[i], re[i]), Q[i].copy(), pe[i], re[i]) for i in range(len(Q))]   # not a view: Q moves
        active = list(range(len(Q)))
        for _ in range(POLISH_STEPS):
            active = [i for i in active if not self.good(pe[i], re[i], tol * 1e-2)]
            if not active:
                break
            Js = self.jacobians(Q[active], frame)
            Tq = np.stack([T_q[i] for i in active])
            if self.position_only:
                es = self.T[:3, 3] - Tq[:, :3, 3]
            else:                               # the body twist from T(q) to the target
                Rt = np.transpose(Tq[:, :3, :3], (0, 2, 1))
                Tinv = np.zeros_like(Tq)
                Tinv[:, :3, :3], Tinv[:, 3, 3] = Rt, 1.0
                Tinv[:, :3, 3] = -np.einsum("kij,kj->ki", Rt, Tq[:, :3, 3])
                es = _log_se3_batch(Tinv @ self.T)
            Q[np.ix_(active, self.solve_idx)] += _least_squares(Js[:, rows][:, :, self.solve_idx], es)
            T_new, pe_new, re_new = self.errors(Q[active])
            still = []
            for i, Tn, p, r in zip(active, T_new, pe_new.tolist(), re_new.tolist()):
                T_q[i], pe[i], re[i] = Tn, p, r
                if not math.isfinite(p + r):
                    continue
                if self._score(p, r) < best[i][0]:
                    best[i] = (self._score(p, r), Q[i].copy(), p, r)
                still.append(i)
            active = still
        return [(q, float(p), float(r)) for _, q, p, r in best]

    def _score(self, pe, re):
        return pe if self.position_only else max(pe, re)


def candidates(analysis, T, free_idx):
    """The raw closed-form candidates ``[(q, notes), ...]`` (full joint vectors) for the target ``T``."""
    a = analysis
    R_t = tuple(tuple(float(T[r, c]) for c in range(3)) for r in range(3))
    p_t = tuple(float(T[r, 3]) for r in range(3))
    R_g = matmul(R_t, transpose(a.R_M))                # g = T M^-1
    p_g = sub(p_t, matvec(R_g, a.p_M))
    B = FloatBackend()
    if a.static:
        K = a.constants
        R, p = reduce_target(B, a.full_axes, free_idx, R_g, p_g)
    else:
        reduced, left, right = reduce_chain(a.full_axes, free_idx)
        K = constants(a.plan, reduced, a.p_M, a.L)
        R, p = reduced_target(R_g, p_g, left, right)
    run(B, a.plan, K, R, p)
    out = []
    for pairs, notes in B.solutions:
        q = [0.0] * a.n
        for i, v in free_idx.items():
            q[i] = v
        for i, v in pairs:
            q[i] = float(v)
        out.append((q, notes))
    return out


def ik_all(robot, target, free=None, within_limits=False, position_only=False, tolerance=DEFAULT_TOLERANCE):
    """Every closed-form solution of ``T_world_tool(q) = target``; see the module docstring.

    Parameters
    ----------
    robot : Robot -- every parameter needs a value.
    target : (4, 4) array_like -- ``T_world_tool`` to reach (a rigid transform).
    free : dict, optional -- ``{joint name: value}`` for joints given rather than solved (a 7-DoF
        arm needs one).
    within_limits : bool -- keep only the solutions within the joint limits.
    position_only : bool -- check (and polish) the tool position only; the target's orientation
        still picks the representative where the position alone leaves a continuum.
    tolerance : float -- a candidate counts when its position error [m] and rotation error [rad]
        are below this after polishing (default 1e-10).

    Returns
    -------
    IKSolutions -- ``solutions`` (k, n); k = 0 for an unreachable target.

    Raises
    ------
    NoClosedFormError (a ``SpecError``) when no closed form applies; ``ValueError`` for a target
    that is not a finite rigid transform or a bad ``free``.
    """
    from ..problem import check_target
    T = check_target(target)
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
        raise SpecError(f"tolerance must be a positive number, got {tolerance!r}")
    a = analyze(robot, free)
    free_idx = free_indices(robot, free)
    _fk_batch(robot)                                   # built once, before the clock
    start = time.perf_counter()
    raw = candidates(a, T, free_idx)
    n, revolute, lower, upper = _joints(robot)
    ver = _Verifier(robot, T, position_only, free_idx, n)
    kept, notes, perr, rerr = [], [], [], []
    Q = np.array([q for q, _ in raw], dtype=float).reshape(len(raw), n)
    T_qs, pes, res = ver.errors(Q)
    pes, res = pes.tolist(), res.tolist()
    rough = [k for k in range(len(raw)) if not ver.good(pes[k], res[k], tolerance * 1e-2)]
    polished = dict(zip(rough, ver.polish(Q[rough], T_qs[rough], [pes[k] for k in rough],
                                          [res[k] for k in rough], tolerance))) if rough else {}
    for k, (q, nts) in enumerate(raw):
        pe, re = pes[k], res[k]
        if k in polished:
            q, pe, re = polished[k]
            q = q.tolist()
            if not ver.good(pe, re, tolerance):
                continue
        q = representative(q, revolute, lower, upper)
        dup = next((k for k, other in enumerate(kept) if same_solution(q, other, revolute)), None)
        if dup is not None:
            notes[dup] = list(dict.fromkeys(notes[dup] + nts))
            continue
        kept.append(q)
        notes.append(nts)
        perr.append(pe)
        rerr.append(re)
    inside = [_inside(q, lower, upper) for q in kept]
    if within_limits:
        sel = [k for k, ok in enumerate(inside) if ok]
        kept, notes, perr, rerr, inside = ([x[k] for k in sel] for x in (kept, notes, perr, rerr, inside))
    sols = np.array(kept, dtype=float).reshape(len(kept), n)
    return IKSolutions(robot.name, sols, inside, notes, np.array(perr), np.array(rerr), a.family,
                       time.perf_counter() - start, candidates=len(raw))


def _inside(q, lower, upper, tol=1e-12):
    return all(lo - tol <= x <= hi + tol for x, lo, hi in zip(q, lower, upper))
