"""The accuracy of ``symkin export --precision single`` (float C for microcontrollers).

For each robot: export the C target in single precision into a temporary folder, build it, and
compare fk, M, tau and qdd on random states with the double-precision CasADi functions
(:func:`symkin.codegen.precision.accuracy`: the normwise relative error of each state,
``max|y_float - y_double| / max|y_double|``). Prints the maximum, the 99th percentile and the
median over the states; docs/codegen.md quotes the numbers.

    python bench/bench_precision.py                    # panda and ur5, 10,000 states each
    python bench/bench_precision.py --robots puma560 --n 1000
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

import symkin
from symkin.codegen.export import export
from symkin.codegen.precision import accuracy

KEYS = ("fk", "M", "tau", "qdd")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="panda,ur5")
    ap.add_argument("--n", type=int, default=10000, help="random states per robot (default 10000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)
    results = {}
    print(f"single vs double precision, normwise relative error over {args.n} random states "
          f"(q within the limits, qd and qdd in [-1, 1])")
    print(f"  {'robot':10s} {'function':8s} {'max':>10s} {'p99':>10s} {'median':>10s}")
    for name in args.robots.split(","):
        robot = symkin.load(name)
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / name
            export(robot, out, targets=["c"], functions=list(KEYS), precision="single", warn=lambda m: None)
            errors = accuracy(robot, out / f"lib{name}.so", KEYS, count=args.n, seed=args.seed)
        results[name] = {}
        for key in KEYS:
            e = errors[key]
            row = {"max": float(e.max()), "p99": float(np.percentile(e, 99)), "median": float(np.median(e))}
            results[name][key] = row
            print(f"  {name:10s} {key:8s} {row['max']:10.2e} {row['p99']:10.2e} {row['median']:10.2e}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
