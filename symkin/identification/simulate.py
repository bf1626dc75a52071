"""Synthetic measurements: the torques of a robot's own model along a trajectory, with stated,
seeded noise and optional friction -- the ``measured.csv`` to try :mod:`identification
<symkin.identification.estimation>` on (``symkin simulate ROBOT TRAJ.csv --noise 0.5 --out
measured.csv``).

``tau = M(q) qdd + C(q, qd) qd + g(q) + friction(qd) + e``, ``e ~ N(0, sigma^2)`` independent on every
torque of every sample (``numpy.random.default_rng(seed)``). The friction is the model's own
(the spec's ``friction``) unless ``friction=(viscous, coulomb)`` is given: then every coordinate
gets ``viscous * qd + coulomb * sign(qd)`` instead (symkin's sign convention, docs/conventions.md;
on a floating base every 1-DoF coordinate: the base's six velocities get none). A robot with multi-DoF
joints reads ``q_1..q_nq`` and ``qd_1..qd_nv``, ``qdd_1..qdd_nv`` (:func:`read_trajectory`).
"""
from __future__ import annotations

import csv

import numpy as np

from ..errors import InputError
from .data import _count, _fast, _slow


def read_trajectory(path, n: int, name: str | None = None, nv: int | None = None):
    """``(t, q, qd, qdd)`` from a CSV with columns ``t, q_1..q_n`` and optionally ``qd_i``, ``qdd_i``
    (what ``symkin excite``, ``symkin plan`` and ``symkin traj`` write); without them ``qd`` and ``qdd``
    are central differences of ``q`` (``numpy.gradient``). ``nv``: the velocity entries of a robot with
    multi-DoF joints (``n`` is then its nq); its ``qd_i`` and ``qdd_i`` must be given (a difference of
    quaternions is not a velocity)."""
    where = name or str(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            first = next(csv.reader(fh), None)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{where}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    if not first:
        raise InputError(f"{where}: the file is empty (it needs a header row: t, q_1..q_{n})")
    header = [h.strip() for h in first]
    col = {h: k for k, h in enumerate(header)}
    if "t" not in col:
        raise InputError(f"{where}: no column 't'; a trajectory has columns t, q_1..q_{n} (and qd_i, qdd_i)")
    counts = {k: _count(col, k) for k in ("q", "qd", "qdd")}
    sizes = {"q": n, "qd": n if nv is None else nv, "qdd": n if nv is None else nv}
    multi = nv is not None and nv != n
    if counts["q"] != n:
        raise InputError(f"{where} has q_1..q_{counts['q']} ({counts['q']} joints); the robot has "
                         + (f"nq = {n} configuration entries (nv = {nv})" if multi else f"{n} joints"))
    for kind in ("qd", "qdd"):
        if counts[kind] not in ((sizes[kind],) if multi else (0, n)):
            raise InputError(f"{where} has {kind}_1..{kind}_{counts[kind]}; give all {sizes[kind]} {kind} columns"
                             + (f" (nv = {nv}: a difference of quaternions is not a velocity)" if multi else " or none"))
    kinds = ["q"] + [k for k in ("qd", "qdd") if counts[k]]
    names = ["t"] + [f"{k}_{i}" for k in kinds for i in range(1, sizes[k] + 1)]
    idx = [col[c] for c in names]
    data = _fast(path, idx, len(header))
    if data is None:
        data = _slow(path, where, header, names, idx)
    if len(data) < 2:
        raise InputError(f"{where}: {len(data)} samples; a trajectory needs at least 2")
    t = data[:, 0]
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise InputError(f"{where} line {k + 3}: t = {t[k + 1]:g} does not increase (previous {t[k]:g})")
    block, start = {}, 1
    for k in kinds:
        block[k], start = data[:, start:start + sizes[k]], start + sizes[k]
    q = block["q"]
    qd = block["qd"] if "qd" in block else np.gradient(q, t, axis=0)
    qdd = block["qdd"] if "qdd" in block else np.gradient(qd, t, axis=0)
    return t, q, qd, qdd


def simulate(robot, q, qd, qdd, noise: float = 0.0, seed: int = 0, friction=None) -> np.ndarray:
    """The ``(N, n)`` torques of ``robot``'s model at the states, plus seeded Gaussian noise of
    standard deviation ``noise`` (N m or N); ``friction=(viscous, coulomb)`` replaces the model's
    friction on every coordinate (see the module docstring)."""
    q, qd, qdd = (np.atleast_2d(np.asarray(a, float)) for a in (q, qd, qdd))
    if robot.free_parameters:
        raise InputError(f"parameter {robot.free_parameters[0]} has no value; give it with "
                         f"--param {robot.free_parameters[0]}=VALUE")
    tau_fn = robot.numeric("tau", friction=friction is None)
    tau = np.array([tau_fn(a, b, c) for a, b, c in zip(q, qd, qdd)], float).reshape(qd.shape)
    if friction is not None:       # on every 1-DoF coordinate (a free-flyer's or ball's velocity has none)
        viscous, coulomb = (float(x) for x in friction)
        joint = np.concatenate([np.full(j.nv, not j.multi_dof) for j in robot.coordinates])
        tau = tau + joint * (viscous * qd + coulomb * np.sign(qd))
    if noise:
        tau = tau + np.random.default_rng(seed).normal(0.0, float(noise), size=tau.shape)
    return tau
