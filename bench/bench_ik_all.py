"""Closed-form IK, every solution: the exported C ``NAME_ik_all``, the generated module's
``NAME.ik_all`` (CPython extension), ``symkin.ik_all`` (Python) and, in the same run, the
numeric ``symkin.ik`` (one solution per call).

    python bench/bench_ik_all.py                      # UR5 and PUMA 560, 10,000 targets
    python bench/bench_ik_all.py --n 2000 --robots ur5,puma560,stanford --json

Targets: seeded random configurations within the joint limits -> FK (4x4, row-major). The C is
timed by a small C program compiled against the export (the Makefile's -O3): chunks of 50
targets timed one by one, the targets swept 11 times; reported are the median and the fastest
chunk, per target (all its solutions) and per solution. Short chunks keep the median honest on a
shared machine (a preempted chunk is an outlier, not the median). Python calls: ``time.perf_counter`` around each call, median.
``symkin.ik``: the default ``auto`` method (compiled fast path), seed = midpoint of the limits,
per call = per solution. IKFast advertises about 5 us for all solutions of a 6-DoF arm.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import symkin  # noqa: E402
from symkin.codegen.export import export  # noqa: E402
from symkin.toolchain import find_compiler  # noqa: E402

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "@name@.h"

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

int main(int argc, char **argv) {
  /* chunks of CHUNK targets timed one by one (short enough to dodge most preemptions on a busy
   * machine), the pool swept `rounds` times; prints ns per target of every chunk */
  enum { CHUNK = 50 };
  long n = atol(argv[2]), k, c;
  int rounds = atoi(argv[3]), r;
  double *T = malloc(sizeof(double) * 16 * n), q[@NAME@_IK_ALL_MAX * @NAME@_N];
  FILE *f = fopen(argv[1], "rb");
  long total = 0;
  if (!f || fread(T, sizeof(double), 16 * n, f) != (size_t)(16 * n)) return 1;
  fclose(f);
  for (r = 0; r < rounds; ++r) {
    long sols = 0;
    for (c = 0; c + CHUNK <= n; c += CHUNK) {
      double t0 = now_ns();
      for (k = c; k < c + CHUNK; ++k) sols += @name@_ik_all(T + 16 * k, q);
      printf("%.3f\n", (now_ns() - t0) / CHUNK);
    }
    total = sols;
  }
  printf("solutions %ld\n", total);
  free(T);
  return 0;
}
"""


def targets(robot, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    fk = robot.numeric("fk")
    return np.array([np.array(fk(q)) for q in rng.uniform(lo, hi, (n, robot.n))])


def median_call(fn, items):
    times = []
    for x in items:
        t0 = time.perf_counter()
        fn(x)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench(name, n, cc, workdir):
    robot = symkin.load(name)
    out = Path(workdir) / name
    export(robot, out, targets=("c", "python"), functions=("fk", "ik_all"))
    Ts = targets(robot, n, seed=1)
    (out / "targets.bin").write_bytes(np.ascontiguousarray(Ts, dtype=np.float64).tobytes())
    (out / "harness.c").write_text(HARNESS.replace("@name@", name).replace("@NAME@", name.upper()))
    exe = out / "harness"
    subprocess.run([cc, "-O3", "-o", str(exe), str(out / "harness.c"), str(out / f"{name}.c"),
                    str(out / f"{name}_ik_all.c"), "-lm"], check=True, cwd=out)
    lines = subprocess.run([str(exe), str(out / "targets.bin"), str(n), "11"], capture_output=True, text=True,
                           check=True).stdout.splitlines()
    per_target = [float(x) for x in lines[:-1]]
    solutions = int(lines[-1].split()[1]) if n % 50 == 0 else int(lines[-1].split()[1]) * n // (n - n % 50)
    c_median, c_min = statistics.median(per_target), min(per_target)
    mean_count = solutions / n

    spec = importlib.util.spec_from_file_location(name, out / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    for T in Ts[:100]:
        mod.ik_all(T)
    py_module = median_call(mod.ik_all, Ts[: min(n, 5000)])
    t0 = time.perf_counter()
    mod.ik_all(Ts)
    py_batch = (time.perf_counter() - t0) / n

    symkin.ik_all(robot, Ts[0])
    py_solver = median_call(lambda T: symkin.ik_all(robot, T), Ts[: min(n, 500)])

    symkin.ik(robot, Ts[0])                      # the one-time builds (compiled fast path)
    m = min(n, 500)
    ok = 0
    times = []
    for T in Ts[:m]:
        t0 = time.perf_counter()
        res = symkin.ik(robot, T)
        times.append(time.perf_counter() - t0)
        ok += res.success
    numeric = statistics.median(times)
    return dict(robot=name, targets=n, mean_solutions=mean_count, c_ns_per_target_median=c_median,
                c_ns_per_target_min=c_min, c_ns_per_solution_median=c_median / mean_count,
                python_module_us_per_call=py_module * 1e6, python_module_batch_us_per_target=py_batch * 1e6,
                symkin_ik_all_ms_per_target=py_solver * 1e3, symkin_ik_numeric_ms_per_solution=numeric * 1e3,
                symkin_ik_numeric_success=ok / m,
                numeric_over_c_per_solution=numeric * 1e9 / (c_median / mean_count))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=10000)
    p.add_argument("--robots", default="ur5,puma560")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    cc = find_compiler()
    if cc is None:
        sys.exit("no C compiler")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.robots.split(","):
            rows.append(bench(name.strip(), args.n, cc, tmp))
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"{'robot':10} {'sols':>5} {'C ns/target':>18} {'C ns/sol':>9} {'NAME.ik_all':>12} {'batch':>8} "
          f"{'ik_all (py)':>12} {'ik numeric':>11} {'ratio/sol':>10}")
    for r in rows:
        print(f"{r['robot']:10} {r['mean_solutions']:5.2f} {r['c_ns_per_target_median']:8.0f} (min {r['c_ns_per_target_min']:4.0f})"
              f" {r['c_ns_per_solution_median']:9.0f} {r['python_module_us_per_call']:9.2f} us {r['python_module_batch_us_per_target']:5.2f} us"
              f" {r['symkin_ik_all_ms_per_target']:9.3f} ms {r['symkin_ik_numeric_ms_per_solution']:8.3f} ms"
              f" {r['numeric_over_c_per_solution']:9.0f}x")
    print("C: median (and fastest) chunk of 50 targets; ratio/sol: symkin.ik numeric per solution "
          "over NAME_ik_all per solution. IKFast advertises ~5 us per target (all solutions).")


if __name__ == "__main__":
    main()
