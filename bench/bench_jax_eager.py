"""Un-jitted (eager) calls of the JAX module: the first call of each batch shape and the repeated calls.

    python bench/bench_jax_eager.py [--functions M,tau,rnea_derivatives] [--shapes 1,7,3x5,50] [--repeats 5]

The Panda's module (``robot.jax``'s text, float64) is loaded twice in one process: with the batch
buckets (``EAGER_BUCKET`` = 64, the default: every batch of at most 64 states runs on 64) and without
(``EAGER_BUCKET = 0``: each batch as it comes). For each, in the order of ``--shapes``: the CPU time of
the first call of a function at that shape (JAX compiles each kind of operation once per array
shape) and the best of ``--repeats`` later calls (wall, ms). The two modules share nothing JAX
compiled only when their arrays' shapes differ, so the unbucketed module runs first. The load average
is printed (the machine may be shared).
"""
from __future__ import annotations

import argparse
import os
import time


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--functions", default="M,tau,rnea_derivatives")
    p.add_argument("--shapes", default="1,7,3x5,50")
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args(argv)
    import jax
    jax.config.update("jax_enable_x64", True)
    import numpy as np
    import symkin
    from symkin.codegen import catalog, learning
    robot = symkin.load("panda")
    keys = a.functions.split(",")
    exported = catalog.collect(robot, keys)
    text = learning.render_array_modules(learning._context(robot), exported, ["jax"])["panda_jax.py"]
    shapes = [tuple(int(d) for d in s.split("x")) if s != "1" else () for s in a.shapes.split(",")]
    rng = np.random.default_rng(1)
    print(f"load average {os.getloadavg()[0]:.1f}; Panda, float64, shapes {shapes}")
    for bucket in (0, 64):
        module = {"__name__": f"panda_jax_eager_{bucket}"}
        exec(compile(text, f"<panda_jax bucket {bucket}>", "exec"), module)
        module["EAGER_BUCKET"] = bucket
        total = 0.0
        for e in exported:
            f = module[e.key]
            for shape in shapes:
                args = [rng.uniform(-1, 1, shape + (size,)) for size in e.in_sizes]
                t = time.process_time()
                jax.block_until_ready(f(*args))
                first = time.process_time() - t
                total += first
                best = np.inf
                for _ in range(a.repeats):
                    t = time.perf_counter()
                    jax.block_until_ready(f(*args))
                    best = min(best, time.perf_counter() - t)
                print(f"EAGER_BUCKET={bucket:<3d} {e.key:18s} {str(shape):8s} first call {first:6.2f} s CPU, "
                      f"then {best * 1e3:7.1f} ms")
        print(f"EAGER_BUCKET={bucket}: first calls {total:.2f} s CPU in all")


if __name__ == "__main__":
    main()
