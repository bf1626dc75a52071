"""The accuracy of a single-precision export (``symkin export ... --precision single``).

:func:`accuracy` loads ``libNAME.so`` of such an export through ctypes, evaluates its functions
on random states in float, and compares them with the robot's double-precision CasADi
functions: for every state the normwise relative error ``max|y_float - y_double| /
max|y_double|`` (the largest entry's error over the largest entry: element-wise relative errors
are meaningless for entries that are zero up to rounding). docs/codegen.md lists the numbers
for the built-in robots (bench/bench_precision.py).

States: ``q`` uniform within the joint limits (within [-pi, pi] where a limit is infinite; with
multi-DoF joints :meth:`~symkin.robot.Robot.random_configuration`, unit quaternions),
``qd`` and ``qdd`` uniform in [-1, 1] (rad/s, rad/s^2); ``tau`` for ``qdd`` is the inverse
dynamics of such a state, so that the accelerations are of order one.
"""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from ..joints import sampling_box
from . import catalog


def states(robot, count: int, seed: int = 0) -> dict:
    """``{"q", "qd", "qdd", "tau"}``, ``(count, nq)`` and ``(count, nv)``: the random states described above."""
    rng = np.random.default_rng(seed)
    if robot.multi_dof:         # nq configuration entries (unit quaternions), nv velocities
        q = np.array([robot.random_configuration(rng) for _ in range(count)])
    else:
        a, b = sampling_box(np.array(robot.lower, float), np.array(robot.upper, float))
        q = rng.uniform(a, b, (count, robot.n))
    qd = rng.uniform(-1, 1, (count, robot.nv))
    qdd = rng.uniform(-1, 1, (count, robot.nv))
    tau_f = robot.function("tau")
    tau = np.array([np.array(tau_f(*x), float).reshape(-1) for x in zip(q, qd, qdd)])
    return {"q": q, "qd": qd, "qdd": qdd, "tau": tau}


def accuracy(robot, library, keys=("fk", "M", "tau", "qdd"), count: int = 1000, seed: int = 0, name=None) -> dict:
    """``{key: errors}``: the normwise relative error of every state (an array of ``count``) for
    the functions ``keys`` of the single-precision library ``library`` (a path to ``libNAME.so``)."""
    name = name or robot.name
    lib = ctypes.CDLL(str(Path(library).resolve()))
    exported = {e.key: e for e in catalog.collect(robot, list(keys))}
    data = states(robot, count, seed)
    out = {}
    for key in keys:
        e = exported[key]
        fn = getattr(lib, f"{name}_{key}_batch")
        fn.restype = ctypes.c_long
        fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * (e.n_in + 1) + [ctypes.c_int]   # ..., threads
        ins = [np.ascontiguousarray(data[a], dtype=np.float32) for a in e.in_names]
        res = np.empty((count,) + tuple(e.out_shape), dtype=np.float32)
        rc = fn(count, *[a.ctypes.data for a in ins], res.ctypes.data, 0)
        if rc != 0:
            raise FloatingPointError(f"{name}_{key}_batch returned {rc}")
        errors = np.empty(count)
        for k in range(count):
            want = np.array(e.function(*(data[a][k] for a in e.in_names)), float).reshape(e.out_shape)
            scale = max(float(np.max(np.abs(want))), np.finfo(float).tiny)
            errors[k] = float(np.max(np.abs(res[k].astype(float) - want))) / scale
        out[key] = errors
    return out


__all__ = ["accuracy", "states"]
