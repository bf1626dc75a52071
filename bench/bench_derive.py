"""``symkin derive`` end to end: wall and CPU time of the whole textbook derivation, per robot.

    python bench/bench_derive.py [ROBOT ...] [--format text] [--repeat 1]

Each run is a fresh ``python -m symkin derive ROBOT --quiet`` (import, load, derivation, rendering),
so the numbers are what a user waits for. The issue's targets on the project's 2-core machine:
puma560 and ur5 at most 30 s, panda at most 60 s. Also prints the per-section times of one
in-process derivation and the size of the document. Wall time depends on the machine's load (other
processes); the CPU time (user + system of the child) much less.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"puma560": 30.0, "ur5": 30.0, "panda": 60.0}
#: issue 28: the worked solution and the symbolic inertias of the Puma, at most 60 s each
EXTRA_TARGETS = {("puma560", "--steps"): 60.0, ("puma560", "--symbolic-inertia"): 60.0}


def run_cli(name, fmt, extra=()):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "symkin", "derive", name, "--quiet", "--format", fmt, *extra],
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{name}: {r.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, r.stdout


def sections(name):
    sys.path.insert(0, str(ROOT))
    import symkin
    from symkin.report.derivation import Options, derive
    opts = Options()
    derive(symkin.load(name), [], opts)
    return opts.timings


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("robots", nargs="*", default=["puma560", "ur5", "stanford", "panda"])
    ap.add_argument("--format", default="text", choices=("text", "latex", "markdown", "json"))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--sections", action="store_true", help="also the per-section times (in-process)")
    args = ap.parse_args()
    print(f"symkin derive ROBOT --format {args.format} (fresh process each run; load: "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    print(f"{'robot':10s} {'wall s':>8s} {'cpu s':>8s} {'target s':>9s} {'lines':>7s} {'chars':>9s}")
    for name in args.robots:
        best = None
        for _ in range(args.repeat):
            wall, cpu, out = run_cli(name, args.format)
            best = (wall, cpu, out) if best is None or wall < best[0] else best
        wall, cpu, out = best
        target = TARGETS.get(name)
        flag = "" if target is None else (" ok" if wall <= target else " OVER")
        print(f"{name:10s} {wall:8.1f} {cpu:8.1f} {target if target else '-':>9} {out.count(chr(10)):7d} "
              f"{len(out):9d}{flag}")
        if args.sections:
            t = sections(name)
            print("           " + ", ".join(f"{k} {v:.1f}" for k, v in t.items()))
    for (name, flag), target in EXTRA_TARGETS.items():
        if name not in args.robots:
            continue
        wall, cpu, out = run_cli(name, args.format, [flag])
        label = f"{name} {flag}"
        print(f"{label:10s} {wall:8.1f} {cpu:8.1f} {target:>9} {out.count(chr(10)):7d} {len(out):9d}"
              f"{' ok' if wall <= target else ' OVER'}")


if __name__ == "__main__":
    main()
