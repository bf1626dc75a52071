"""Closed loops: the generated constrained forward dynamics (qdd with its lambda) of the Delta robot and
of the MJCF linkage gripper (tests/data/mjcf/linkage_gripper.xml) vs Pinocchio's constraintDynamics,
in the same run, and symkin.assemble's Newton iterations from seeds within 0.1 rad.

Both sides are called from Python, one state per call (the generated module's compiled backend, and
pinocchio's bindings: each call pays its Python overhead), and per state in a batch of 10,000 (the
generated module's batch path; Pinocchio in a Python loop). Run: python bench/bench_constraints.py
"""
from __future__ import annotations

import math
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

import symkin  # noqa: E402
from symkin.codegen.export import export  # noqa: E402
from symkin.constraints import closed_form as cf  # noqa: E402


def _time(f, reps):
    f()
    t0 = time.perf_counter()
    for _ in range(reps):
        f()
    return (time.perf_counter() - t0) / reps * 1e9


def _states(robot, name, rng, k):
    S = robot.numeric("null_space")
    out = []
    for _ in range(k):
        if name == "delta":
            v = {s.name: x for s, x in robot.parameters.items()}
            dims = (v["sB"] / (2 * math.sqrt(3)), v["sP"] / (2 * math.sqrt(3)), v["L"], v["l"])
            p = [rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-1.3, -0.9)]
            q = symkin.assemble(robot, cf.delta_ik(*dims, p))
        else:
            q = symkin.assemble(robot, [rng.uniform(-0.3, 0.3)])
        qd = (S(q) @ rng.normal(size=S(q).shape[1])).ravel()
        out.append((q, qd, rng.normal(size=robot.n) * 0.01))
    return out


def main():
    import pinocchio as pin
    from helpers import import_generated
    from pin_constraints import constraint_models, constraint_setup, pinocchio_model
    rng = np.random.default_rng(0)
    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robots = {"delta": symkin.load("delta"), "gripper": symkin.load(str(ROOT / "tests/data/mjcf/linkage_gripper.xml"))}
    for name, robot in robots.items():
        out = Path(tempfile.mkdtemp(prefix=f"bench_{name}_"))
        t0 = time.perf_counter()
        res = export(robot, out, targets=("c", "python"), functions=("qdd", "constraint_forces"))
        build = time.perf_counter() - t0
        mod = import_generated(out, robot.name)
        model, frames = pinocchio_model(robot)
        if name == "gripper":                 # Pinocchio has no joint coupling: the two <connect> loops only
            cms_robot = robot.__class__.__new__(robot.__class__)
            cms_robot.__dict__.update(robot.__dict__)
            cms_robot.constraints = [c for c in robot.constraints if c.type != "joint"]
            cms = constraint_models(cms_robot, model, frames)
        else:
            cms = constraint_models(robot, model, frames)
        data, models, datas = constraint_setup(model, cms)
        settings = pin.ProximalSettings(1e-12, 1e-12, 1)
        q, qd, tau = _states(robot, name, rng, 1)[0]
        t_sym = _time(lambda: mod.qdd(q, qd, tau), 2000)
        t_pin = _time(lambda: pin.constraintDynamics(model, data, q, qd, tau, models, datas, settings), 2000)
        Q = np.tile(q, (10000, 1))
        V = np.tile(qd, (10000, 1))
        T = np.tile(tau, (10000, 1))
        t_batch = _time(lambda: mod.qdd(Q, V, T), 3) / 10000
        rows.append((name, robot.n, len(robot.constraint_rows), t_sym, t_batch, t_pin, build, bool(res.built)))
        # Newton from seeds within 0.1 rad
        iters = []
        ind = [robot.joint_names.index(j) for j in robot.independent_coordinates()]
        for q, _, _ in _states(robot, name, rng, 20):
            seed = q + rng.uniform(-0.1, 0.1, robot.n)
            seed[ind] = q[ind]
            iters.append(symkin.assemble(robot, q[ind], seed=seed, full=True).iterations)
        rows[-1] += (max(iters), float(np.mean(iters)))
    print("| robot | joints | rows | symkin qdd, one call (ns) | symkin qdd, per state in a batch (ns) | "
          "Pinocchio constraintDynamics, one call (ns) | ratio one call | ratio batch | export+build (s) | "
          "Newton iterations from 0.1 rad (max / mean) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, n, m, ts, tb, tp, build, built, imax, imean in rows:
        print(f"| {name} | {n} | {m} | {ts:.0f} | {tb:.0f} | {tp:.0f} | {ts / tp:.2f} | {tb / tp:.2f} | {build:.1f} "
              f"| {imax} / {imean:.1f} |" + ("" if built else " (not built: NumPy fallback)"))


if __name__ == "__main__":
    main()
