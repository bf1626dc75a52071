"""Two generated JAX modules of the finger-less Panda against each other and the C batch, in one process.

    python bench/bench_jax_modules.py BEFORE_DIR [--python PY] [--functions tau,M,qdd,rnea_derivatives]
                                      [--batches 1,1000,100000] [--rounds 3]

For a change of the JAX target: BEFORE_DIR holds ``panda_arm_jax.py`` exported by another symkin (e.g.
``main``'s: ``symkin.codegen.export.export(robot, DIR, targets=["c", "python", "jax"], ...)`` with the
URDF of bench_learning.py); this script exports the same robot with the symkin it runs from (C, Python,
JAX: the "after" module and the C batch) and times, per function and batch, ``jax.jit`` of both modules
and the C batch (``threads=1``) in interleaved rounds (each time the best of 3 calls; 2 at 100,000
states), printing ns per state as min-max over the rounds, the ratios to the C per round and before /
after per round, and the first call of each (trace + XLA compile at that batch size). Values are checked
against the C (< 1e-10 relative) first. The timing runs in ``--python`` (default: this Python), which
needs only JAX and NumPy: e.g. ADAM's environment with JAX 0.6 (bench_adam.py). XLA_FLAGS as given by the
caller (the module's ``XLA_FLAGS_CPU`` turns on multi-output fusion). The load average is printed: the
machine may be shared.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from timing import best

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "bench" / ".cache" / "jax_modules"


def load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", nargs="?", help="a folder with panda_arm_jax.py exported by another symkin")
    p.add_argument("--python", default=sys.executable, help="the Python (with JAX) that runs the timing")
    p.add_argument("--functions", default="tau,M,qdd,rnea_derivatives")
    p.add_argument("--batches", default="1,1000,100000")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--worker", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        return worker(json.loads(args.worker))
    if not args.before:
        p.error("give BEFORE_DIR")
    sys.path.insert(0, str(ROOT / "tests"))
    sys.path.insert(0, str(ROOT / "bench"))
    sys.path.insert(0, str(ROOT))
    import symkin
    from bench_learning import panda_arm_urdf
    from symkin.codegen.export import export
    functions = args.functions.split(",")
    robot = symkin.load(str(panda_arm_urdf())).without_friction()
    shutil.rmtree(CACHE, ignore_errors=True)
    export(robot, CACHE, targets=["c", "python", "jax"], name="panda_arm",     # tau: qdd's input
           functions=functions + ([] if "tau" in functions else ["tau"]))
    job = dict(before=str(Path(args.before).resolve()), functions=functions, rounds=args.rounds,
               batches=[int(b) for b in args.batches.split(",")])
    env = dict(os.environ, JAX_ENABLE_X64="1", PYTHONPATH="")
    return subprocess.run([args.python, str(Path(__file__).resolve()), "--worker", json.dumps(job)], env=env).returncode


def worker(job) -> int:
    import jax
    import numpy as np
    jax.config.update("jax_enable_x64", True)
    sys.path.insert(0, str(CACHE))
    import panda_arm as cmod
    functions = job["functions"]
    modules = {"before": load(Path(job["before"]) / "panda_arm_jax.py", "panda_arm_jax_before"),
               "after": load(CACHE / "panda_arm_jax.py", "panda_arm_jax_after")}
    print(f"JAX {jax.__version__}, XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}, multi-output fusion "
          f"{modules['after'].MULTI_OUTPUT_FUSION}, load average {os.getloadavg()}", flush=True)

    for name in functions:
        jitted = {k: jax.jit(getattr(m, name)) for k, m in modules.items()}
        for n in job["batches"]:
            rng = np.random.default_rng(n)
            Q, V, A = rng.uniform(-1.5, 1.5, (n, 7)), rng.uniform(-1, 1, (n, 7)), rng.uniform(-1, 1, (n, 7))
            host = (Q,) if name == "M" else (Q, V, cmod.tau(Q, V, A)) if name == "qdd" else (Q, V, A)
            dev = [jax.block_until_ready(jax.numpy.asarray(x)) for x in host]
            ref = getattr(cmod, name)(*host)
            ref = ref if isinstance(ref, tuple) else (ref,)
            first = {}
            for k, f in jitted.items():
                t0 = time.perf_counter()
                y = jax.block_until_ready(f(*dev))
                first[k] = time.perf_counter() - t0
                y = y if isinstance(y, tuple) else (y,)
                diff = max(float(np.abs(np.asarray(a).reshape(b.shape) - b).max() / max(1.0, np.abs(b).max()))
                           for a, b in zip(y, ref))
                if diff >= 1e-10:
                    raise SystemExit(f"error: {k} {name} differs from the C by {diff:.1e}")
            reps = 3 if n < 100000 else 2
            times = {"C": [], **{k: [] for k in jitted}}
            for _ in range(job["rounds"]):
                times["C"].append(best(lambda: getattr(cmod, name)(*host, threads=1), reps) / n * 1e9)
                for k, f in jitted.items():
                    times[k].append(best(lambda: jax.block_until_ready(f(*dev)), reps) / n * 1e9)
            c = np.array(times["C"])
            cells = [f"C {c.min():.0f}-{c.max():.0f}"]
            for k in jitted:
                t = np.array(times[k])
                cells.append(f"{k} {t.min():.0f}-{t.max():.0f} ({(t / c).min():.1f}-{(t / c).max():.1f}x C; "
                             f"first call {first[k]:.1f} s)")
            b, a = np.array(times["before"]), np.array(times["after"])
            print(f"{name} N={n} ns/state: " + " | ".join(cells)
                  + f" | before/after {(b / a).min():.1f}-{(b / a).max():.1f}x", flush=True)
    print(f"load average after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
