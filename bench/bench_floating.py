"""Floating-base robots: build times, SX sizes and per-call times next to Pinocchio, and whole-body IK.

    python bench/bench_floating.py [--robots solo12,talos] [--calls 2000] [--ik 50]

For solo12 and talos (full, grippers locked) on a free base, in one run on this machine:

* build: wall time of the CasADi SX functions ``M``, ``tau``, ``qdd``, ``rnea_derivatives``,
  ``aba_derivatives``, ``com``, ``Ag``, ``dAg_v`` (the derivatives in the tangent space) and
  their SX instruction counts;
* per call: each function through ``robot.numeric`` (CasADi's virtual machine, not compiled C) next
  to Pinocchio's Python bindings of ``crba``, ``rnea``, ``aba``, ``computeRNEADerivatives``,
  ``computeABADerivatives``, ``ccrba`` (median of ``--calls`` calls; both pay a Python call);
* IK: ``symkin.ik`` on talos with both feet fixed and both hands as pose targets (four frames),
  targets from random reachable upper-body configurations: success rate and median time.

The compiled C of an export (``symkin export ... --floating-base``) against Pinocchio's C++ is
measured by bench/bench_codegen.py for fixed-base robots; this script does not compile.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

ROBOTS = {"solo12": ("solo_description/robots/solo12.urdf", {}, []),
          "talos": ("talos_data/robots/talos_full_v2.urdf",
                    {"lock": {"gripper_left_joint": 0.0, "gripper_right_joint": 0.0}}, ["gripper_"])}
FUNCTIONS = ("M", "tau", "qdd", "rnea_derivatives", "aba_derivatives", "com", "Ag", "dAg_v")


def median_time(fn, calls):
    ts = []
    for _ in range(calls):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def bench_robot(key, calls):
    import pinocchio as pin
    import symkin
    from robot_data import robots_dir
    rel, opts, locked = ROBOTS[key]
    path = str(robots_dir() / rel)
    r = symkin.load(path, floating_base=True, **opts)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    if locked:
        ids = [model.getJointId(n) for n in model.names if any(n.startswith(p) for p in locked)]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    data = model.createData()
    rng = np.random.default_rng(0)
    q = r.random_configuration(rng)
    v, a = rng.normal(size=(2, r.nv))
    print(f"\n{key}: nq = {r.nq}, nv = {r.nv}")
    print(f"  {'function':18s} {'build s':>8s} {'SX instr':>9s} {'symkin us':>10s} {'pinocchio us':>13s}  pinocchio")
    pins = {"M": ("crba", lambda: pin.crba(model, data, q)),
            "tau": ("rnea", lambda: pin.rnea(model, data, q, v, a)),
            "qdd": ("aba", lambda: pin.aba(model, data, q, v, a)),
            "rnea_derivatives": ("computeRNEADerivatives", lambda: pin.computeRNEADerivatives(model, data, q, v, a)),
            "aba_derivatives": ("computeABADerivatives", lambda: pin.computeABADerivatives(model, data, q, v, a)),
            "com": ("centerOfMass", lambda: pin.centerOfMass(model, data, q)),
            "Ag": ("ccrba", lambda: pin.ccrba(model, data, q, v)),
            "dAg_v": ("computeCentroidalMomentumTimeVariation",
                      lambda: pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a))}
    total = 0.0
    for name in FUNCTIONS:
        opt = {"friction": False} if name in ("tau", "qdd", "rnea_derivatives", "aba_derivatives") else {}
        t = time.perf_counter()
        f = r.function(name, **opt)
        build = time.perf_counter() - t
        total += build
        if name in ("rnea_derivatives", "aba_derivatives"):
            args = [q, v, a]
            call = lambda: f(*args)       # noqa: E731
        else:
            nf = r.numeric(name, **opt)
            args = {"M": [q], "com": [q], "Ag": [q], "dAg_v": [q, v]}.get(name, [q, v, a])
            call = lambda: nf(*args)      # noqa: E731
        ours = median_time(call, calls)
        label, pcall = pins[name]
        theirs = median_time(pcall, calls)
        print(f"  {name:18s} {build:8.2f} {f.n_instructions():9d} {ours * 1e6:10.1f} {theirs * 1e6:13.1f}  {label}")
    print(f"  total SX build: {total:.1f} s")
    return r


def bench_ik(r, trials):
    import symkin
    from helpers import TALOS_FEET as feet, TALOS_HANDS as hands, talos_reach_configurations
    fk = {n: r.numeric("fk", link=n) for n in feet + hands}
    q0, reach = talos_reach_configurations(r, np.random.default_rng(1), trials)
    symkin.ik(r, {h: fk[h](q0) for h in hands}, q0=q0, fixed=feet)      # builds the task function
    times, ok, foot = [], 0, 0.0
    for qt in reach:
        t = time.perf_counter()
        res = symkin.ik(r, {h: fk[h](qt) for h in hands}, q0=q0, fixed=feet)
        times.append(time.perf_counter() - t)
        ok += res.success
        foot = max(foot, *(np.abs(fk[f](res.q)[:3, 3] - fk[f](q0)[:3, 3]).max() for f in feet))
    print(f"\ntalos IK, 2 feet fixed + 2 hand poses: {ok}/{trials} solved, median {np.median(times) * 1e3:.2f} ms, "
          f"feet moved at most {foot:.1e} m")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="solo12,talos")
    p.add_argument("--calls", type=int, default=2000)
    p.add_argument("--ik", type=int, default=50)
    args = p.parse_args(argv)
    robots = {}
    for key in args.robots.split(","):
        robots[key] = bench_robot(key.strip(), args.calls)
    if "talos" in robots and args.ik:
        bench_ik(robots["talos"], args.ik)


if __name__ == "__main__":
    main()
