"""The benchmarks' timer: the best wall time of a call over several repeats."""
from __future__ import annotations

import time


def best(fn, repeats: int) -> float:
    """The shortest of ``repeats`` wall times (s) of ``fn()``."""
    out = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out
