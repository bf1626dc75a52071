"""The JAX module's blocked evaluation: one piece against blocks of B states, per function (Panda).

    python bench/bench_jax_blocks.py [--functions qdd,rnea_derivatives] [--batches 1000,10000,100000]
                                     [--blocks 0,128,256,512] [--rounds 3]

The finger-less Panda of bench_learning.py (no friction), float64, XLA:CPU's multi-output fusion on (the
flag the module names as XLA_FLAGS_CPU). Every function is generated with the blocked path
(``learning.BLOCK_QUANTITIES`` and ``BLOCK_OPS`` opened up, the size rule's shift 0), then jitted once
per column with the module's ``BLOCK`` set to that column's B (0: one piece; a batch of fewer than 2 B
states is one piece too), and timed against the exported C batch (one thread) on the same inputs.
Per round (rounds interleaved, each the best of 3 calls): the wall time and the CPU time of the
process (every thread's, ``time.process_time``) per state. On a shared machine the CPU time is the
steadier number: the wall time counts the time the process waited for a core. Prints the ranges over
the rounds and each column's first call (trace + compile).
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

from timing import best_wall_cpu

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
CACHE = ROOT / "bench" / ".cache" / "jax_blocks"
XLA_FLAGS_CPU = "--xla_backend_extra_options=xla_cpu_use_multi_output_fusion=true"


def timed(f, n):
    """(wall, CPU) seconds per state of f(): each the best of 3 calls."""
    wall, cpu = best_wall_cpu(f, 3)
    return wall / n, cpu / n


def span(xs):
    return f"{min(xs) * 1e9:.0f}-{max(xs) * 1e9:.0f}"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--functions", default="qdd,rnea_derivatives")
    p.add_argument("--batches", default="1000,10000,100000")
    p.add_argument("--blocks", default="0,128,256,512")
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args(argv)
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " " + XLA_FLAGS_CPU).strip()
    functions = args.functions.split(",")
    blocks = [int(b) for b in args.blocks.split(",")]
    print(f"load average before: {os.getloadavg()}")
    import jax
    import jax.numpy as jnp
    jax.config.update("jax_enable_x64", True)
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(ROOT))
    import symkin
    from bench_learning import args_of, panda_arm_urdf, states
    from symkin.codegen import learning
    from symkin.codegen.export import export
    robot = symkin.load(str(panda_arm_urdf())).without_friction()
    out = CACHE / "c"
    shutil.rmtree(out, ignore_errors=True)
    export(robot, out, targets=["c", "python"], functions=functions, name="panda_arm")
    sys.path.insert(0, str(out))
    import panda_arm as cmod
    learning.BLOCK_QUANTITIES, learning.BLOCK_OPS = tuple(functions), 0
    learning.block_shift = lambda n_ops: 0          # each column's B is the block of the function
    print("ns per state (range over the rounds): wall | CPU time of the process; first call (trace + compile)")
    for name in functions:
        fn = robot.jax(name)
        module = fn.__globals__
        assert module["MULTI_OUTPUT_FUSION"], "the XLA flag did not reach the module (JAX before 0.10?)"
        for n in [int(b) for b in args.batches.split(",")]:
            Q, V, A = states(n, seed=n)
            host = args_of(name, Q, V, A, A)
            a = [jax.block_until_ready(jnp.asarray(x)) for x in host]
            jitted, first = {}, {}
            for b in blocks:
                module["BLOCK"] = b
                f = jax.jit(lambda *x: fn(*x))          # a function of its own: traced again for this B
                t0 = time.perf_counter()
                jax.block_until_ready(f(*a))
                first[b], jitted[b] = time.perf_counter() - t0, f
            cf = getattr(cmod, name)
            times = {b: [] for b in blocks}
            times["C"] = []
            for _ in range(args.rounds):
                for b in blocks:
                    module["BLOCK"] = b
                    times[b].append(timed(lambda: jax.block_until_ready(jitted[b](*a)), n))
                times["C"].append(timed(lambda: cf(*host, threads=1), n))
            for b, ts in times.items():
                label = "C batch, 1 thread" if b == "C" else ("one piece" if b == 0 else f"blocks of {b}")
                extra = "" if b == "C" else f"  first call {first[b]:.1f} s"
                print(f"{name:<17} N={n:<7} {label:<18} wall {span([t[0] for t in ts]):>12} | "
                      f"CPU {span([t[1] for t in ts]):>12}{extra}", flush=True)
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
