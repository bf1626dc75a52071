"""Multi-target (whole-body) IK speed: ``symkin.ik`` on talos (36 DoF on a free base) with both feet
fixed and both hands as pose targets (four frames), targets from random reachable upper-body
configurations.

    python bench/bench_ik_multi.py [--trials 50] [--backends c,casadi] [--repeat 3]

Prints, per backend (``c``: the whole descent in generated C, :mod:`symkin.codegen.ik_multi`;
``casadi``: the NumPy loop on CasADi's virtual machine, the fallback without a compiler), the success
rate, the median and 90th-percentile wall time of a solve, the median CPU time of a solve (the
process's, so that a loaded machine shows), the median number of iterations and of attempts, and
the CPU time per iteration. Each pass over the targets is repeated ``--repeat`` times, backends
interleaved, and the range of the medians printed. The first call per backend (building and
compiling, cached on the robot and on disk) is timed apart. Not a test: speed depends on the machine
and its load.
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



def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=50)
    p.add_argument("--backends", default="c,casadi")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args(argv)
    from helpers import TALOS_FEET as FEET, TALOS_HANDS as HANDS, talos_reach_configurations
    from robot_data import robots_dir

    import symkin
    r = symkin.load(str(robots_dir() / "talos_data/robots/talos_full_v2.urdf"), floating_base=True,
                    lock={"gripper_left_joint": 0.0, "gripper_right_joint": 0.0})
    fk = {n: r.numeric("fk", link=n) for n in FEET + HANDS}
    q0, reach = talos_reach_configurations(r, np.random.default_rng(1), args.trials)
    targets = [{h: fk[h](qt) for h in HANDS} for qt in reach]
    print(f"talos: nq = {r.nq}, nv = {r.nv}; 2 feet fixed + 2 hand poses, {args.trials} targets")
    backends = args.backends.split(",")
    for backend in backends:
        t = time.perf_counter()
        symkin.ik(r, targets[0], q0=q0, fixed=FEET, backend=backend)
        print(f"  {backend}: first call (build, compile or load from the disk cache) {time.perf_counter() - t:.1f} s")
    runs = {b: [] for b in backends}
    for _ in range(args.repeat):
        for backend in backends:
            wall, cpu, its, att, ok = [], [], [], [], 0
            for tg in targets:
                t, c = time.perf_counter(), time.process_time()
                res = symkin.ik(r, tg, q0=q0, fixed=FEET, backend=backend)
                cpu.append(time.process_time() - c)
                wall.append(time.perf_counter() - t)
                its.append(res.iterations)
                att.append(res.attempts)
                ok += res.success
            runs[backend].append((np.array(wall), np.array(cpu), np.array(its), np.array(att), ok))
    for backend in backends:
        for wall, cpu, its, att, ok in runs[backend]:
            print(f"  {backend:7s}: {ok}/{len(targets)} solved, median wall {np.median(wall) * 1e3:.2f} ms "
                  f"(p90 {np.percentile(wall, 90) * 1e3:.2f}), median CPU {np.median(cpu) * 1e3:.2f} ms "
                  f"(p90 {np.percentile(cpu, 90) * 1e3:.2f}), "
                  f"median {np.median(its):.0f} iterations, {np.mean(att):.2f} attempts on average, "
                  f"{np.sum(cpu) / np.sum(its) * 1e6:.0f} us CPU per iteration")
        med = [np.median(w) * 1e3 for w, *_ in runs[backend]]
        medc = [np.median(c) * 1e3 for _, c, *_ in runs[backend]]
        print(f"  {backend:7s}: median per solve over the repeats: wall {min(med):.2f}-{max(med):.2f} ms, "
              f"CPU {min(medc):.2f}-{max(medc):.2f} ms")


if __name__ == "__main__":
    main()
