"""Multi-target (whole-body) IK speed: ``symkin.ik`` on talos (36 DoF on a free base) with both feet
fixed and both hands as pose targets (four frames), targets from random reachable upper-body
configurations.

    python bench/bench_ik_multi.py [--trials 50] [--backends auto,casadi]

Prints, per backend (``auto``: the task function and the group step compiled to C, ``casadi``: CasADi's
virtual machine), the success rate, the median and 90th-percentile time of a solve, the median number
of iterations and the time per iteration; and the cost of one task-function call and of the KKT solve
on this machine. The first call per backend (building and compiling the functions, cached on the
robot and on disk) is timed apart. Not a test: speed depends on the machine and its load.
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

FEET = ["left_sole_link", "right_sole_link"]
HANDS = ["gripper_left_base_link", "gripper_right_base_link"]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=50)
    p.add_argument("--backends", default="auto,casadi")
    args = p.parse_args(argv)
    import symkin
    from robot_data import robots_dir
    from symkin.inverse_kinematics import multi_step
    r = symkin.load(str(robots_dir() / "talos_data/robots/talos_full_v2.urdf"), floating_base=True,
                    lock={"gripper_left_joint": 0.0, "gripper_right_joint": 0.0})
    fk = {n: r.numeric("fk", link=n) for n in FEET + HANDS}
    rng = np.random.default_rng(1)
    lo, hi = np.array(r.lower), np.array(r.upper)
    upper = [7 + k - 1 for k, name in enumerate(r.joint_names) if name.startswith(("arm_", "torso_"))]
    q0 = r.neutral()
    q0[2] = 1.05
    targets = []
    for _ in range(args.trials):
        qt = q0.copy()
        qt[upper] = rng.uniform(np.maximum(lo[upper], -1.5), np.minimum(hi[upper], 1.5))
        targets.append({h: fk[h](qt) for h in HANDS})
    print(f"talos: nq = {r.nq}, nv = {r.nv}; 2 feet fixed + 2 hand poses, {args.trials} targets")
    for backend in args.backends.split(","):
        t = time.perf_counter()
        symkin.ik(r, targets[0], q0=q0, fixed=FEET, backend=backend)
        first = time.perf_counter() - t
        fns = multi_step.functions(r, HANDS + FEET, 0.25, backend)
        times, its, ok = [], [], 0
        for tg in targets:
            t = time.perf_counter()
            res = symkin.ik(r, tg, q0=q0, fixed=FEET, backend=backend)
            times.append(time.perf_counter() - t)
            its.append(res.iterations)
            ok += res.success
        times, its = np.array(times), np.array(its)
        fns.tasks.set(0, q0)
        t = time.perf_counter()
        for _ in range(2000):
            fns.tasks.run()
        call = (time.perf_counter() - t) / 2000
        print(f"  {backend:7s} ({fns.backend}): {ok}/{len(targets)} solved, median {np.median(times) * 1e3:.2f} ms, "
              f"p90 {np.percentile(times, 90) * 1e3:.2f} ms, median {np.median(its):.0f} iterations, "
              f"{np.sum(times) / np.sum(its) * 1e6:.0f} us per iteration; task function {call * 1e6:.1f} us; "
              f"first call (build, compile) {first:.1f} s")
    K = np.random.default_rng(0).random((r.nv + 12, r.nv + 12)) + (r.nv + 12) * np.eye(r.nv + 12)
    b = np.ones(r.nv + 12)
    t = time.perf_counter()
    for _ in range(2000):
        np.linalg.solve(K, b)
    print(f"  one {r.nv + 12}x{r.nv + 12} KKT solve (LAPACK through NumPy): {(time.perf_counter() - t) / 2000 * 1e6:.1f} us")


if __name__ == "__main__":
    main()
