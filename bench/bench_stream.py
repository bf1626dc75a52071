"""Streamed identification of a Panda log: rows per second, in memory vs streamed, and peak memory.

    python bench/bench_stream.py [--rows 400000] [--memory-rows 2000000] [--no-dask] [--only-memory]

* evaluation and accumulation alone (arrays in memory, no reading): the compiled SIMD kernel of
  the base regressor's non-zero columns (symkin.identification.kernel) and, for comparison, the
  fallback without a compiler (the same columns by CasADi's virtual machine); rows per second of
  wall clock and per CPU-second (the machine is shared: the CPU rate is what two idle cores give,
  times two), with the floating-point rate of the rank-k updates (sum_j m_j^2 multiply-adds per row)
  against one NumPy A^T A of the Panda's 69 columns on one core;
* ``identify --method ls`` in memory (``estimation.identify`` on the arrays: its stacked regressor,
  the same sums) and streamed from ``--rows`` rows over 8 Parquet files, and on a 2-worker
  ``LocalCluster``; ``eval tau --input`` rows per second;
* end to end: ``symkin identify panda 'log*.parquet' --method ls`` as a process (start to exit; wall
  and the child's CPU seconds from ``getrusage``), and the streamed path's stages one at a time
  (reading Parquet into chunks; the compiled kernel alone; kernel and accumulation; the whole
  ``identify_log``), each the best of three, wall and CPU;
* without a C compiler (``PATH`` without cc, gcc, clang; a fresh robot): CasADi's virtual machine
  against the compiled kernel, evaluation and accumulation per CPU-second;
* ``--memory-rows`` (default 2,000,000; 0 skips it): a synthetic Panda log of that many rows over 20
  files (10 Parquet, 10 CSV) identified (``ls``, ``wls``, ``physical``) by ``symkin identify`` in a
  fresh process; its peak RSS from ``getrusage(RUSAGE_CHILDREN)`` of a small launcher (the issue's
  limit: 300 MB). Generating the files takes minutes.

Goal (issue 30): 1 million rows/s on 2 cores.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from helpers import log_columns as columns  # noqa: E402


def panda():
    import symkin
    from symkin.identification.base_parameters import base_parameters
    robot = symkin.load("panda")
    return robot, base_parameters(robot, numeric=True, exact=False)


def states(robot, B, rows, seed=0):
    """Random states, torques from the base parameters plus noise (blocks of 4096)."""
    from symkin.identification import stream
    ev = stream.regressor_rows(robot, B)
    theta = B.numeric_values()
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2, 2, (rows, 7))
    qd, qdd = rng.normal(size=(2, rows, 7))
    tau = np.concatenate([np.einsum("jkb,b->kj", ev.rows(q[s:s + 4096], qd[s:s + 4096], qdd[s:s + 4096]), theta)
                          for s in range(0, rows, 4096)])
    return q, qd, qdd, tau + rng.normal(size=tau.shape) * 0.01


def timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def kernels(robot, B, rows=200_000):
    from symkin.identification import stream
    from symkin.identification.linalg import one_blas_thread
    q, qd, qdd, tau = states(robot, B, rows)
    ev = stream.regressor_rows(robot, B)
    mac = sum(len(ev.nz[j]) ** 2 for j in ev.keep)
    print(f"\n== accumulation of {rows:,} Panda states in memory (no reading)")
    print(f"non-zero columns per joint {[len(ev.nz[j]) for j in ev.keep]} of {B.count}: {mac:,} multiply-adds "
          f"per row for the rank-k updates (against {7 * B.count ** 2:,} for the full W_j^T W_j)")
    stream.samples_normal(robot, B, q[:2048], qd[:2048], qdd[:2048], tau[:2048])        # warm
    _, wall, cpu = timed(lambda: stream.samples_normal(robot, B, q, qd, qdd, tau))
    A = np.random.default_rng(1).normal(size=(1024, B.count))
    with one_blas_thread():
        t0 = time.thread_time()
        for _ in range(50):
            A.T @ A
        peak = 50 * 1024 * B.count * (B.count + 1) / (time.thread_time() - t0)      # syrk: b(b+1)/2 MACs
    print(f"compiled kernel ({ev.backend}): {rows / wall:,.0f} rows/s wall, {rows / cpu:,.0f} rows per CPU-second "
          f"(two idle cores: ~{2 * rows / cpu:,.0f} rows/s)")
    print(f"NumPy A^T A (1024 x {B.count}) on one core: {peak / 1e9:.1f} GFlop/s; the rank-k updates at "
          f"{rows / cpu:,.0f} rows per CPU-second are {2 * mac * rows / cpu / 1e9:.1f} GFlop/s "
          f"({2 * mac * rows / cpu / peak:.0%} of it, evaluation included)")
    no_compiler(robot.name, q[:20_000], qd[:20_000], qdd[:20_000], tau[:20_000], rows / cpu)
    os.environ["SYMKIN_NO_KERNEL"] = "1"
    try:
        k = rows // 10
        stream.samples_normal(robot, B, q[:2048], qd[:2048], qdd[:2048], tau[:2048])
        _, wall_f, cpu_f = timed(lambda: stream.samples_normal(robot, B, q[:k], qd[:k], qdd[:k], tau[:k]))
        print(f"fallback (CasADi function {stream.regressor_rows(robot, B).backend}, no SIMD kernel): "
              f"{k / wall_f:,.0f} rows/s wall, {k / cpu_f:,.0f} per CPU-second")
    finally:
        del os.environ["SYMKIN_NO_KERNEL"]
    return rows / wall, rows / cpu


def no_compiler(name, q, qd, qdd, tau, compiled_rate):
    """Evaluation and accumulation with no C compiler to be found (a fresh robot, PATH emptied)."""
    import warnings

    import symkin
    from symkin.identification import stream
    from symkin.identification.base_parameters import base_parameters
    saved = {k: os.environ.get(k) for k in ("PATH", "CC")}
    os.environ["PATH"], _ = "/nonexistent", os.environ.pop("CC", None)
    try:
        bare = symkin.load(name)
        B = base_parameters(bare, numeric=True, exact=False)
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            stream.samples_normal(bare, B, q[:2048], qd[:2048], qdd[:2048], tau[:2048])
        k = len(q)
        _, _, cpu = timed(lambda: stream.samples_normal(bare, B, q, qd, qdd, tau))
        print(f"no C compiler ({stream.regressor_rows(bare, B).backend}, CasADi's virtual machine): {k / cpu:,.0f} "
              f"rows per CPU-second, {compiled_rate / (k / cpu):.1f} times slower than the compiled kernel; "
              f"warning: {str(said[0].message)[:90] if said else '(none)'}...")
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def stages(robot, B, files):
    """The streamed path's parts one at a time, best of three (rows/s wall, rows per CPU-second)."""
    from symkin.batch import logs
    from symkin.identification import stream
    lay = logs.check_same(files, robot.n)
    ev = stream.regressor_rows(robot, B)
    X = states(robot, B, 50_000, seed=3)

    def read():
        return sum(len(a) for f in files for _, a in logs.blocks(f, lay))

    def kernel():
        for s in range(0, 50_000, 1024):
            ev.block(X[0][s:s + 1024], X[1][s:s + 1024], X[2][s:s + 1024])
        return 50_000

    def accumulate():
        stream.samples_normal(robot, B, *X)
        return 50_000

    def whole():
        return stream.identify_log(robot, files, "ls")[0].samples
    print("stages of the streamed path (best of 3; the kernel alone on one thread, the accumulation on two):")
    out = {}
    for name, fn in (("read Parquet into chunks", read), ("compiled kernel alone", kernel),
                     ("kernel + accumulation", accumulate), ("identify_log (all)", whole)):
        best_w = best_c = 0.0
        for _ in range(3):
            n, wall, cpu = timed(fn)
            best_w, best_c = max(best_w, n / wall), max(best_c, n / cpu)
        out[name] = best_c
        print(f"  {name:<28}{best_w:>12,.0f} rows/s wall {best_c:>12,.0f} rows per CPU-second")
    return out


END_TO_END = """
import sys
from symkin.cli import main
sys.exit(main(["identify", "panda", sys.argv[1], "--method", "ls", "--json"]))
"""
CHILD = """
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
code = subprocess.call(sys.argv[1:], stdout=subprocess.DEVNULL)
u = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"code": code, "seconds": time.perf_counter() - t0, "cpu": u.ru_utime + u.ru_stime,
                  "maxrss_kb": u.ru_maxrss}))
"""


def end_to_end(rows, tmp):
    """``symkin identify panda 'log*.parquet' --method ls`` from process start to exit."""
    script = tmp / "e2e.py"
    script.write_text(END_TO_END)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-c", CHILD, sys.executable, str(script), str(tmp / "log*.parquet")],
                          capture_output=True, text=True, env=env, check=True)
    stat = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"end to end, symkin identify panda 'log*.parquet' --method ls: exit {stat['code']}, {stat['seconds']:.1f} s "
          f"({rows / stat['seconds']:,.0f} rows/s wall, {rows / stat['cpu']:,.0f} rows per CPU-second of the process, "
          f"start-up, imports and the kernel's load included; peak RSS {stat['maxrss_kb'] / 1024:.0f} MB)")
    return rows / stat["seconds"], rows / stat["cpu"]


def streamed(robot, B, rows, tmp, dask=True):
    import pyarrow as pa
    import pyarrow.parquet as pq
    from symkin import batch
    from symkin.identification import data, estimation, stream
    q, qd, qdd, tau = states(robot, B, rows, seed=2)
    t = np.arange(rows) * 1e-3
    files, per = [], rows // 8
    for k in range(8):
        s = slice(k * per, (k + 1) * per if k < 7 else rows)
        path = tmp / f"log{k}.parquet"
        pq.write_table(pa.table(columns(t[s], q=q[s], qd=qd[s], qdd=qdd[s], tau=tau[s])), path)
        files.append(str(path))
    print(f"\n== identify ls, a Panda log of {rows:,} rows over 8 Parquet files")
    samples = data.Samples(t, q, qd, qdd, tau)
    mem, wall_m, cpu_m = timed(lambda: estimation.identify(robot, samples, "ls"))
    print(f"in memory (estimation.identify: the same sums, and the stacked regressor for the predicted torques): "
          f"{rows / wall_m:,.0f} rows/s wall, {rows / cpu_m:,.0f} per CPU-second")
    (fit, info), wall, cpu = timed(lambda: stream.identify_log(robot, files, "ls"))
    same = np.abs(fit.theta - mem.theta).max() / np.abs(mem.theta).max()
    print(f"streamed from Parquet: {rows / wall:,.0f} rows/s wall, {rows / cpu:,.0f} per CPU-second "
          f"(two idle cores: ~{2 * rows / cpu:,.0f} rows/s); estimates equal in-memory to {same:.1e}")
    out = {"stream_wall": rows / wall, "stream_cpu": rows / cpu}
    out["e2e_wall"], out["e2e_cpu"] = end_to_end(rows, tmp)
    out["stages"] = stages(robot, B, files)
    if dask:
        (dfit, dinfo), wall_d, _ = timed(lambda: stream.identify_log(robot, files, "ls", dask="local:2"))
        print(f"LocalCluster, 2 workers: {rows / wall_d:,.0f} rows/s ({wall_d:.1f} s including the cluster's start "
              f"and each worker's set-up); equal to one machine: {np.array_equal(dfit.theta, fit.theta)}")
        out["dask"] = rows / wall_d
    n, wall_e, _ = timed(lambda: batch.evaluate(robot, "tau", files, out=str(tmp / "tau.parquet")))
    print(f"eval tau --input: {n / wall_e:,.0f} rows/s")
    return out


MEMORY = """
import sys
from symkin.cli import main
sys.exit(main(["identify", "panda", *sys.argv[2:], "--method", sys.argv[1], "--json"]))
"""
LAUNCH = """
import json, resource, subprocess, sys, time
t0 = time.perf_counter()
code = subprocess.call(sys.argv[1:], stdout=subprocess.DEVNULL)
print(json.dumps({"code": code, "seconds": time.perf_counter() - t0,
                  "maxrss_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


def memory(robot, B, rows, tmp):
    import pyarrow as pa
    import pyarrow.csv as pa_csv
    import pyarrow.parquet as pq
    print(f"\n== peak memory: symkin identify on a Panda log of {rows:,} rows over 20 files (10 Parquet, 10 CSV)")
    per = rows // 20
    t0 = time.perf_counter()
    for k in range(20):
        q, qd, qdd, tau = states(robot, B, per, seed=10 + k)
        table = pa.table(columns((k * per + np.arange(per)) * 1e-3, q=q, qd=qd, qdd=qdd, tau=tau))
        if k % 2:
            pa_csv.write_csv(table, tmp / f"day{k:02d}.csv")
        else:
            pq.write_table(table, tmp / f"day{k:02d}.parquet", row_group_size=65536)
    print(f"(files written in {time.perf_counter() - t0:.0f} s; stacked base regressor would be "
          f"{rows * 7 * B.count * 8 / 2 ** 30:.1f} GiB)")
    script = tmp / "run.py"
    script.write_text(MEMORY)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for method in ("ls", "wls", "physical"):
        proc = subprocess.run([sys.executable, "-c", LAUNCH, sys.executable, str(script), method,
                               str(tmp / "*.parquet"), str(tmp / "*.csv")], capture_output=True, text=True, env=env)
        stat = json.loads(proc.stdout.strip().splitlines()[-1])
        print(f"{method:<9} exit {stat['code']}, peak RSS {stat['maxrss_kb'] / 1024:.0f} MB (limit 300 MB), "
              f"{stat['seconds']:.0f} s process start to exit ({rows / stat['seconds']:,.0f} rows/s)")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=int, default=400_000)
    p.add_argument("--memory-rows", type=int, default=2_000_000)
    p.add_argument("--no-dask", action="store_true")
    p.add_argument("--only-memory", action="store_true", help="the peak-memory run alone")
    args = p.parse_args(argv)
    model = "?"
    if os.path.exists("/proc/cpuinfo"):
        with open("/proc/cpuinfo") as fh:
            model = next((line.split(":", 1)[1].strip() for line in fh if line.startswith("model name")), "?")
    print(f"machine: {os.cpu_count()} cores ({model}); load average before: {os.getloadavg()}")
    robot, B = panda()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if not args.only_memory:
            kernels(robot, B)
            streamed(robot, B, args.rows, tmp, dask=not args.no_dask)
        if args.memory_rows:
            (tmp / "mem").mkdir()
            memory(robot, B, args.memory_rows, tmp / "mem")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
