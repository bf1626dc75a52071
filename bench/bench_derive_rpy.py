"""``symkin derive --fk`` of URDF chains with general ``rpy`` origins (issue 24): CPU time per chain.

    python bench/bench_derive_rpy.py [N ...]          (default: 4 6 8 12 joints)

Each element of every ``A_i`` holds ``c_i``, ``s_i`` and 1, so each element of ``T_0^n`` has up to
3^n terms. Before the bounded product, SymPy's took 9 s at 6 joints, more than 90 s at 8 and more
than 240 s at 12; now the pose is multiplied in the printing pipeline's trig arithmetic and, over
the size budget (8000 terms), reported as skipped. Prints joints, CPU seconds of the child
(user + system), wall seconds, and whether T_0^n was derived or skipped.
"""
from __future__ import annotations

import json
import os
import random
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def rpy_chain(n: int, seed: int = 24) -> str:
    rng = random.Random(seed)
    out = ['<robot name="rpy"><link name="l0"/>']
    for i in range(1, n + 1):
        rpy = " ".join(f"{rng.uniform(-1.5, 1.5):.4f}" for _ in range(3))
        xyz = " ".join(f"{rng.uniform(-0.3, 0.3):.3f}" for _ in range(3))
        out.append(f'<link name="l{i}"/><joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                   f'<child link="l{i}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
                   '<limit lower="-2" upper="2" effort="1" velocity="1"/></joint>')
    return "".join(out) + "</robot>"


def main(argv):
    sizes = [int(a) for a in argv] or [4, 6, 8, 12]
    print(f"{'joints':>6} {'cpu s':>8} {'wall s':>8}  T_0^n")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"rpy{n}.urdf"
            path.write_text(rpy_chain(n))
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            r = subprocess.run([sys.executable, "-m", "symkin", "derive", str(path), "--fk", "--quiet",
                                "--format", "json"], capture_output=True, text=True,
                               env=dict(os.environ, PYTHONPATH=str(ROOT)))
            wall = time.perf_counter() - t
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            if r.returncode != 0:
                raise SystemExit(f"{n} joints: {r.stderr.strip()}")
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            skipped = [s["quantity"] for s in json.loads(r.stdout).get("skipped", [])]
            print(f"{n:>6} {cpu:8.1f} {wall:8.1f}  {'skipped' if 'T' in skipped else 'derived'}")


if __name__ == "__main__":
    main(sys.argv[1:])
