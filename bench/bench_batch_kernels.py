"""The batch kernels against the single-state C function on the same states, in cache, one thread.

    python bench/bench_batch_kernels.py [--robot panda] [--rounds 5] [--lanes 8|4|2]
                                        [--functions tau,M,qdd,rnea_derivatives,aba_derivatives,dqdd_dq,regressor]

bench_batch.py measures 100,000 states, where a function with a large result (the regressor: 5.5 kB
a state) is bound by the memory bandwidth, not by its kernel. This one isolates the kernels: it
exports the robot (C), writes a small C program that calls, in alternation, the single-state function
on each of 64 pseudo-random states (as NAME_bench does, the results into an array of 64) and
``NAME_<key>_batch`` on the same 64 states (threads = 1), each timed as the best of 20 windows of 20
passes, and prints ns per state of both, their ratio and the largest difference of the results
(relative to the largest entry). Inputs and results stay in L1/L2. The load average is printed
(shared machine: the ratio of one round is what counts). Numbers: bench/README.md.

``--lanes 4`` (or 2) measures a narrower variant than the CPU's own: the export is built with every
variant (``--portable``) and ``-DSYMKIN_BATCH_LANES=4``, so an AVX-512 machine runs the AVX2 + FMA kernels
(what an AVX2-only CPU gets).
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "bench" / ".cache" / "batch_kernels"
sys.path[:0] = [str(ROOT / "tests"), str(ROOT)]
POOL = 64

PROGRAM = """#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{name}.h"
#define P {pool}
static double now_ns(void) {{ struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec * 1e9 + t.tv_nsec; }}
static double in_[{n_in}][P * {width}];
static double single_[{n_out}][P * {max_out}], batch_[{n_out}][P * {max_out}];
int main(int argc, char **argv) {{
  int rounds = argc > 1 ? atoi(argv[1]) : 5;
  unsigned long long s = 88172645463325252ULL;
  int a, i, r, w; long k; double t0, best_s, best_b, diff, ref;
  for (a = 0; a < {n_in}; ++a) for (i = 0; i < P * {width}; ++i) {{
    s ^= s << 13; s ^= s >> 7; s ^= s << 17;
    in_[a][i] = (((double)(s >> 11) / 9007199254740992.0) * 2.0 - 1.0) * 2.0;
  }}
{body}  return 0;
}}
"""

FUNCTION = """  for (r = 0; r < rounds; ++r) {{
    best_s = best_b = 1e300;
    for (w = 0; w < 20; ++w) {{
      t0 = now_ns();
      for (i = 0; i < 20; ++i) for (k = 0; k < P; ++k) {name}_{key}({single});
      t0 = (now_ns() - t0) / (20.0 * P); if (t0 < best_s) best_s = t0;
      t0 = now_ns();
      for (i = 0; i < 20; ++i) {name}_{key}_batch(P, {batch}, 1);
      t0 = (now_ns() - t0) / (20.0 * P); if (t0 < best_b) best_b = t0;
    }}
    diff = 0; ref = 0;
    for (a = 0; a < {n_out}; ++a) for (i = 0; i < P * {size}; ++i) {{
      const double d = fabs(single_[a][i] - batch_[a][i]);
      if (!(d <= diff)) diff = d;
      if (fabs(single_[a][i]) > ref) ref = fabs(single_[a][i]);
    }}
    printf("%-17s single %8.1f ns  batch %8.1f ns  ratio %5.2f  max diff %.1e\\n", "{key}", best_s, best_b,
           best_s / best_b, diff / (ref > 1 ? ref : 1));
    fflush(stdout);
  }}
"""


def program(name, m, keys):
    """The C source timing ``keys`` of the generated module ``m`` (its _FUNCTIONS table)."""
    specs = {key: m._FUNCTIONS[key] for key in keys}
    width = max(size for names, inputs, shapes, _ in specs.values() for size, _batched in inputs)
    n_in = max(len(names) for names, *_ in specs.values())
    n_out = max(len(shapes) for *_, shapes, _ in specs.values())
    sizes = {key: [math.prod(s) for s in spec[2]] for key, spec in specs.items()}
    body = []
    for key, (names, inputs, shapes, _) in specs.items():
        if len(set(sizes[key])) != 1:
            raise SystemExit(f"{key}: outputs of different sizes are not supported here")
        single = ", ".join([f"in_[{a}] + k * {inputs[a][0]}" for a in range(len(names))]
                           + [f"single_[{o}] + k * {s}" for o, s in enumerate(sizes[key])])
        batch = ", ".join([f"in_[{a}]" for a in range(len(names))] + [f"batch_[{o}]" for o in range(len(shapes))])
        body.append(FUNCTION.format(name=name, key=key, single=single, batch=batch, n_out=len(shapes),
                                    size=sizes[key][0]))
    return PROGRAM.format(name=name, pool=POOL, n_in=n_in, width=width, n_out=n_out,
                          max_out=max(max(v) for v in sizes.values()), body="".join(body))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="panda")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--lanes", type=int, choices=(2, 4, 8), default=None,
                   help="use no variant wider than this (an AVX-512 host measures the AVX2 kernels with 4)")
    p.add_argument("--functions", default="tau,M,qdd,rnea_derivatives,aba_derivatives,dqdd_dq,regressor")
    opts = p.parse_args()
    from helpers import import_generated
    name, keys = opts.robot, opts.functions.split(",")
    out = CACHE / name
    shutil.rmtree(out, ignore_errors=True)
    CACHE.mkdir(parents=True, exist_ok=True)
    (CACHE.parent / ".gitignore").write_text("*\n")
    print("load average before", os.getloadavg(), flush=True)
    subprocess.run([sys.executable, "-m", "symkin", "export", name, "--out", str(out), "--target", "c,python",
                    "--functions", ",".join(keys),
                    *(["--portable", "--cflags", f"-O3 -Wall -Wextra -DSYMKIN_BATCH_LANES={opts.lanes}"] if opts.lanes else [])],
                   check=True, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                   stdout=subprocess.DEVNULL)
    m = import_generated(out, name, "extension")
    (out / "kernels_bench.c").write_text(program(name, m, keys))
    cc = os.environ.get("CC") or shutil.which("cc") or "gcc"
    subprocess.run([cc, "-O2", "-I", str(out), str(out / "kernels_bench.c"), str(out / f"lib{name}.a"),
                    "-o", str(out / "kernels_bench"), "-lm", "-pthread"], check=True)
    subprocess.run([str(out / "kernels_bench"), str(opts.rounds)], check=True)
    print("load average after", os.getloadavg())


if __name__ == "__main__":
    main()
