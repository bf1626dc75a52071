"""``symkin excite``: CPU seconds of the whole command and the condition number it reaches.

    python bench/bench_excite.py [--robots planar2r,ur5,panda] [--repeat 2]

Each run is a fresh process (``python -m symkin excite ROBOT --out ... --json`` at the default
options, as the README runs it, and the identify tutorial's short call on the UR5), timed by the
CPU seconds it and its children used (``resource.getrusage``: user + system), so a loaded machine
inflates the numbers less than wall time. The condition number is recomputed from the written CSV
(the numeric base regressor row by row, unit columns, NumPy's SVD) and must equal the printed one.
The ``before`` column is the previous method's (``-log det C`` with the exact Coulomb sign, 3 starts,
constraints at 24 points per highest-harmonic period, tolerance 1e-6), measured on the same machine
before the change; see docs/identification.md, "Excitation trajectories".
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: the previous method at the default options: (CPU s of the command, cond)
BEFORE = {"planar2r": (6.4, 5.146), "ur5": (21.4, 6.111), "panda": (35.2, 7.441)}
TUTORIAL = ["--harmonics", "2", "--period", "8", "--rate", "100", "--starts", "1", "--samples", "30"]


def run(robot, extra, out):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run([sys.executable, "-m", "symkin", "excite", robot, "--out", str(out), "--force", "--json",
                        *extra], capture_output=True, text=True, env=env, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, json.loads(p.stdout)["cond"]


def independent_cond(robot_name, path):
    import symkin
    robot = symkin.load(robot_name)
    n = robot.n
    arr = np.loadtxt(path, delimiter=",", skiprows=1)
    f = robot.numeric("base_regressor")
    W = np.vstack([np.asarray(f(*x), float) for x in zip(arr[:, 1:1 + n], arr[:, 1 + n:1 + 2 * n], arr[:, 1 + 2 * n:])])
    W = W / np.linalg.norm(W, axis=0)
    s = np.linalg.svd(W, compute_uv=False)
    return s[0] / s[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="planar2r,ur5,panda")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    cases = [(r, [], "defaults") for r in args.robots.split(",")] + [("ur5", TUTORIAL, "tutorial")]
    print("| robot | options | CPU s (runs) | cond | cond from the CSV | before: CPU s, cond |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        for robot, extra, label in cases:
            out = Path(d) / f"{robot}_{label}.csv"
            runs = [run(robot, extra, out) for _ in range(args.repeat)]
            conds = {c for _, c in runs}
            assert len(conds) == 1, f"{robot}: not deterministic: {conds}"
            cond = runs[0][1]
            mine = independent_cond(robot, out)
            assert abs(mine / cond - 1) < 1e-9, (robot, cond, mine)
            before = BEFORE.get(robot) if label == "defaults" else None
            cpu = ", ".join(f"{c:.2f}" for c, _ in runs)
            print(f"| {robot} | {label} | {cpu} | {cond:.4g} | {mine:.4g} | "
                  f"{'%.1f s, %.4g' % before if before else '-'} |", flush=True)


if __name__ == "__main__":
    main()
