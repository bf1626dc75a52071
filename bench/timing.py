"""The benchmarks' timers: the best wall time (and CPU time) of a call over several repeats."""
from __future__ import annotations

import time


def best(fn, repeats: int) -> float:
    """The shortest of ``repeats`` wall times (s) of ``fn()``."""
    return best_wall_cpu(fn, repeats)[0]


def best_wall_cpu(fn, repeats: int) -> tuple:
    """The shortest of ``repeats`` wall times and, separately, of their process CPU times (s) of ``fn()``
    (CPU time: what a loaded machine inflates least)."""
    wall = cpu = float("inf")
    for _ in range(repeats):
        t0, p0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - p0)
    return wall, cpu
