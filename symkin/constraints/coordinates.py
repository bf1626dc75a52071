"""Checking a robot's constraints once (frames that exist, independent rows) and choosing the
independent coordinates (the actuated joints, or a rank-revealing choice).

The rank is structural: ``Phi_q`` is evaluated at seeded random configurations (and random values of
parameters without one); a row that is a combination of the rows before it at every sample is
redundant (the out-of-plane row of a planar loop closed by a ``point``). For a spec that is an error
naming the rows (keep the independent ones with ``axes:``); for an MJCF file (MuJoCo tolerates
redundant equality rows) the redundant rows are left out, said in ``robot.notes`` and a warning.
"""
from __future__ import annotations

import warnings

import numpy as np

from ..errors import SpecError, SpecWarning
from .model import AXES, WORLD, row_names

SAMPLES = 3
RANK_TOL = 1e-9


def _samples(robot, f, extra=()):
    rng = np.random.default_rng(20261224)
    lo = np.array([max(v, -np.pi) for v in robot.lower])
    hi = np.array([min(v, np.pi) for v in robot.upper])
    nfree = len(robot.free_parameters)
    out = []
    for _ in range(SAMPLES):
        args = [rng.uniform(lo, hi)]
        args += [rng.normal(size=robot.n) for _ in extra]
        if nfree:
            args.append(rng.uniform(0.5, 1.5, nfree))
        out.append(np.atleast_2d(np.asarray(f(*args), dtype=float)))
    return out


def check_frames(robot, constraints, where="constraints"):
    """Every frame a constraint names is a frame of the robot, every joint a joint."""
    frames = set(robot.link_names)
    joints = {j.name for j in robot.joints}
    for k, c in enumerate(constraints):
        what = f"{where}[{k}] ({c.name})" if where else c.name
        names = [c.a, c.b] if c.type == "joint" else [c.a] + ([c.b] if c.b is not None else [])
        pool, kind = (joints, "joint") if c.type == "joint" else (frames, "frame")
        for role, name in zip(("a", "b"), names):
            if name is None:
                continue
            if name not in pool:
                shown = ", ".join(sorted(pool)[:12]) + (", ..." if len(pool) > 12 else "")
                extra = "" if c.type == "joint" else f" or {WORLD}"
                raise SpecError(f"{what}.{role}: {name!r} is not a {kind} of {robot.name} ({kind}s: {shown}{extra})")
        if c.type == "joint" and c.a == c.b:
            raise SpecError(f"{what}: a joint coupled to itself")
        if c.type != "joint" and c.a == c.b:
            raise SpecError(f"{what}: both ends are frame {c.a!r}")


def independent_rows(robot):
    """``(kept, redundant)``: row indices of ``Phi_q`` (structural, see the module docstring)."""
    f = robot.numeric("constraint_jacobian")
    A = np.hstack(_samples(robot, f))                # m x (SAMPLES n): the rows' span over the samples
    kept, basis = [], np.zeros((0, A.shape[1]))
    scale = max(1.0, float(np.max(np.abs(A)))) if A.size else 1.0
    for i in range(A.shape[0]):
        r = A[i]
        if basis.shape[0]:
            r = r - basis.T @ (basis @ r)
            r = r - basis.T @ (basis @ r)
        if np.linalg.norm(r) > RANK_TOL * scale * np.sqrt(A.shape[1]):
            kept.append(i)
            basis = np.vstack([basis, r / np.linalg.norm(r)])
    zero = [i for i in range(A.shape[0]) if np.max(np.abs(A[i])) <= RANK_TOL * scale]
    return kept, [i for i in range(A.shape[0]) if i not in kept], zero


def drop_rows(robot, redundant):
    """Leave the redundant rows out of the constraints (by their ``axes``)."""
    import dataclasses
    out, i = [], 0
    for c in robot.constraints:
        keep = []
        for k in c.axes:
            if i not in redundant:
                keep.append(k)
            i += 1
        if keep:
            out.append(dataclasses.replace(c, axes=tuple(keep)))
    return out


def finish(robot, policy="error"):
    """Check the robot's constraints (rows independent, actuated joints valid); ``policy="drop"`` leaves
    structurally redundant rows out with a note and a warning (MJCF), ``"error"`` refuses them (spec)."""
    if not robot.constraints:
        return robot
    check_frames(robot, robot.constraints)
    _fresh(robot)
    kept, redundant, zero = independent_rows(robot)
    if redundant:
        names = row_names(robot.constraints)
        bad = ", ".join(names[i] for i in redundant)
        if policy != "error" and set(redundant) == set(zero):
            still = ("identically zero (the parts do not move relative to each other along them: the "
                     "out-of-plane rows of a planar loop, or parts fixed or locked together)")
        else:
            still = ("redundant (a combination of the other rows at every configuration, e.g. the "
                     "out-of-plane row of a planar loop)")
        if policy == "error":
            raise SpecError(f"constraints: over-constrained: rank {len(kept)} of {len(names)} rows; "
                            f"{bad} {'is a combination' if len(redundant) == 1 else 'are combinations'} of the "
                            f"other rows at every configuration (keep the independent rows with axes: [...])")
        robot.constraints = drop_rows(robot, set(redundant))
        msg = f"constraints: row{'s' if len(redundant) > 1 else ''} {bad} left out: {still}"
        robot.notes.append(msg)
        warnings.warn(msg, SpecWarning)
        _fresh(robot)
    m = sum(c.rows for c in robot.constraints)
    if m > robot.n:
        raise SpecError(f"constraints: {m} independent rows for {robot.n} joints: the mechanism cannot move")
    if robot.actuated:
        check_actuated(robot, robot.actuated)
    return robot


def _fresh(robot):
    from ..model import Memo
    robot.memo = Memo()


def check_actuated(robot, names):
    """The actuated joints: coordinates of the robot, as many as the mobility, determining the others."""
    coords = robot.joint_names
    for name in names:
        if name not in coords:
            raise SpecError(f"--actuated {name}: not a joint coordinate of {robot.name} "
                            f"(coordinates: {', '.join(coords)})")
    if len(set(names)) != len(names):
        raise SpecError("--actuated: a joint is named twice")
    m = sum(c.rows for c in robot.constraints)
    dof = robot.n - m
    if len(names) != dof:
        raise SpecError(f"--actuated: {len(names)} joints named, but the closed mechanism has {dof} degree"
                        f"{'s' if dof != 1 else ''} of freedom ({robot.n} joints, {m} constraint rows)")
    dep = [k for k, c in enumerate(coords) if c not in names]
    if dep:
        f = robot.numeric("constraint_jacobian")
        ranks = [np.linalg.matrix_rank(P[:, dep], tol=1e-9 * max(1.0, np.max(np.abs(P)))) for P in _samples(robot, f)]
        if max(ranks) < len(dep):
            raise SpecError(f"--actuated {','.join(names)}: these joints do not determine the others "
                            f"(the constraint Jacobian of {', '.join(coords[k] for k in dep)} is singular)")


def independent_coordinates(robot):
    """``(independent, dependent)`` coordinate indices: the actuated joints when named (spec
    ``actuated:``, ``--actuated``), else the columns left by a column-pivoted QR of ``Phi_q`` at a seeded
    random configuration (its pivots, the best-conditioned columns, are the dependent coordinates)."""
    key = ("kinematics", "independent_coordinates", tuple(robot.actuated))

    def compute():
        coords = robot.joint_names
        if robot.actuated:
            ind = [coords.index(a) for a in robot.actuated]
        else:
            import scipy.linalg
            P = _samples(robot, robot.numeric("constraint_jacobian"))[0]
            _, _, piv = scipy.linalg.qr(P, pivoting=True)
            dep = sorted(piv[:P.shape[0]].tolist())
            ind = [k for k in range(robot.n) if k not in dep]
        ind = sorted(ind)
        dep = [k for k in range(robot.n) if k not in ind]
        return ind, dep
    return robot.memo.get(key, compute)


def axes_of(kind, items, field):
    """``axes: [x, y]`` -> row indices of a constraint of type ``kind``."""
    names = AXES[kind]
    if not isinstance(items, (list, tuple)) or not items:
        raise SpecError(f"{field}: a list of rows from {', '.join(names)}")
    out = []
    for it in items:
        if it not in names:
            raise SpecError(f"{field}: {it!r} is not a row of a {kind} constraint ({', '.join(names)})")
        out.append(names.index(it))
    if len(set(out)) != len(out):
        raise SpecError(f"{field}: a row is named twice")
    return tuple(sorted(out))
