"""Trajectory optimisation: ``symkin.optimal_control.plan`` on a 7-DoF arm, 50 intervals, minimum torque.

    python bench/bench_plan.py [--robot panda] [--runs 5] [--intervals 50] [--duration 2.0]

Seeded random start and goal configurations inside the middle half of the joint ranges (at rest).
Prints, per run, IPOPT's iterations and status, the wall and CPU time of the whole ``plan()`` call
(the first run also builds the NLP, which later runs of the same shape reuse; the robot's functions
and the compiled point functions are made once per process, first, and reported apart), and the time
of the CLI ``symkin plan`` from process start. The CPU time is the better measure on a shared machine.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def states(robot, rng):
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    mid, span = (lo + hi) / 2, hi - lo
    return mid + rng.uniform(-0.25, 0.25, robot.n) * span, mid + rng.uniform(-0.25, 0.25, robot.n) * span


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="panda")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--intervals", type=int, default=50)
    p.add_argument("--duration", type=float, default=2.0)
    args = p.parse_args(argv)
    import symkin
    from symkin.optimal_control import plan, point_functions
    robot = symkin.load(args.robot)
    w0, c0 = time.perf_counter(), time.process_time()
    _, _, backend = point_functions(robot)
    robot.numeric("tau"), robot.numeric("qdd")
    print(f"{args.robot} ({robot.n} joints), {args.intervals} intervals, {args.duration} s, minimum torque; "
          f"backend {backend.value}")
    print(f"one-time per process: functions and compiled point functions {time.perf_counter() - w0:.2f} s wall, "
          f"{time.process_time() - c0:.2f} s CPU (the C is compiled once per machine and cached)")
    rng = np.random.default_rng(0)
    walls, cpus = [], []
    print(f"{'run':>4} {'status':<28} {'iter':>5} {'wall s':>8} {'CPU s':>7} {'solve s':>8}")
    for k in range(args.runs):
        q0, q1 = states(robot, rng)
        w, c = time.perf_counter(), time.process_time()
        traj = plan(robot, q0, q1, duration=args.duration, intervals=args.intervals)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
        print(f"{k:>4} {traj.status:<28} {traj.iterations:>5} {walls[-1]:>8.3f} {cpus[-1]:>7.3f} {traj.time_s:>8.3f}")
    print(f"median plan(): {np.median(walls):.3f} s wall, {np.median(cpus):.3f} s CPU")
    q0, q1 = states(robot, rng)
    cmd = [sys.executable, "-m", "symkin", "plan", args.robot, "--from", ",".join(repr(float(x)) for x in q0),
           "--to", ",".join(repr(float(x)) for x in q1), "--duration", str(args.duration), "--intervals",
           str(args.intervals), "--quiet"]
    w = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    print(f"CLI `symkin plan {args.robot} ...`: {time.perf_counter() - w:.2f} s wall from process start "
          f"(exit {proc.returncode})")


if __name__ == "__main__":
    main()
