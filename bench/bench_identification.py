"""Identification: the generated regressor vs Pinocchio, identify on 10,000 samples, base_parameters().

    python bench/bench_identification.py [--iterations 200000] [--samples 10000]

* C: ``symkin export panda --functions regressor,base_regressor`` and its ``make bench`` (ns per
  call, a pool of 64 states) next to Pinocchio's ``computeJointTorqueRegressor`` in
  bench/pinocchio_harness.cpp (the same loop, the same compiler, -O3; the harness is shared with
  bench_codegen.py and cached in bench/.cache). Target: ratio at most 0.5.
* identify: ``estimation.identify`` on ``--samples`` states of the Panda (an excitation trajectory,
  torques from symkin's own model plus noise), ``ls``, ``wls`` and ``physical``; the first call
  includes building the CasADi functions, the second is warm; and ``symkin identify`` on the same
  data as a CSV, process start to exit. Target: under 2 s.
* streaming (``--stream-rows``, default 400,000): ``identify --method ls`` of a Panda log of that
  many rows over 8 Parquet files (positions, rates and torques given), rows per second from reading
  to the normal equations, on this machine and on a 2-worker ``LocalCluster`` (``--dask``), and the
  fraction of the machine's floating-point rate the accumulation ``W_j^T W_j`` (``2 n b^2`` flop per
  row: 67 kflop for the Panda's 69 base parameters) reaches, against one NumPy ``A^T A`` of the
  same shape per core; and ``symkin eval panda tau --input ... --out tau.parquet`` rows per second.
  Goal: 1 million rows/s on 2 cores.
* base_parameters(): a fresh 7-DoF robot each time, the built-in Panda (symbolic geometry: exact
  coefficients) and the example-robot-data Panda and xArm7 URDFs (numeric). Target: under 10 s.
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))


def regressor_c(iters, out_root):
    import bench_codegen as bc

    import symkin
    binary = bc.harness()
    robot = symkin.load("panda")
    out = out_root / "panda"
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "symkin", "export", "panda", "--out", str(out),
                    "--functions", "regressor,base_regressor,tau"], capture_output=True, text=True, check=True)
    export_s = time.perf_counter() - t0
    subprocess.run(["make", "-s", "-C", str(out), "bench"], check=True)
    gen = bc.parse_table(subprocess.run([str(out / "panda_bench"), str(iters)], capture_output=True, text=True,
                                        check=True).stdout)
    model = bc.pinocchio_model(robot)
    (out / "pinocchio_model.txt").write_text(bc.model_text(model))
    ref = bc.parse_table(subprocess.run([str(binary), str(out / "pinocchio_model.txt"), str(iters)],
                                        capture_output=True, text=True, check=True).stdout)
    pin_ns = ref["computeJointTorqueRegressor"]
    print("\n== Panda regressor, C, ns per call (same loop, same compiler, -O3)")
    for key in ("regressor", "base_regressor", "tau"):
        versus = pin_ns if key != "tau" else ref["rnea"]
        name = "computeJointTorqueRegressor" if key != "tau" else "rnea"
        print(f"{key:<16}{gen[key]:>9.1f}   {name:<28}{versus:>9.1f}   ratio {gen[key] / versus:.2f}")
    print(f"export (3 functions, built library): {export_s:.2f} s")
    return gen["regressor"] / pin_ns


def identify_timing(N, tmp):
    import symkin
    from symkin.cli import main
    from symkin.identification import data, estimation, excitation
    robot = symkin.load("panda")
    ex = excitation.excite(robot, harmonics=3, period=10.0, rate=N / 10.0, starts=1, max_iter=50)
    t, q, qd, qdd = ex.sample(N / 10.0)
    f = robot.numeric("tau")
    tau = np.array([f(*s) for s in zip(q, qd, qdd)])
    tau += np.random.default_rng(0).normal(size=tau.shape) * 0.01 * (tau.max(0) - tau.min(0))
    S = data.Samples(t, q, qd, qdd, tau)
    print(f"\n== identify, Panda (built-in), {len(t)} samples (excitation cond {ex.cond:.3g})")
    results = {}
    for method in ("ls", "wls", "physical"):
        fresh = symkin.load("panda")
        t0 = time.perf_counter()
        estimation.identify(fresh, S, method)
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        fit = estimation.identify(fresh, S, method)
        warm = time.perf_counter() - t0
        results[method] = (cold, warm)
        steps = f"; {fit.iterations} Newton steps of the barrier method" if method == "physical" else ""
        print(f"{method:<9} first call {cold:6.2f} s (builds the functions), warm {warm:6.2f} s; "
              f"residual RMS / noise {np.round(fit.residual_rms / (0.01 * (tau.max(0) - tau.min(0))), 2)}{steps}")
    path = tmp / "panda_data.csv"
    data.write_csv(path, t, {"q": q, "qd": qd, "qdd": qdd, "tau": tau})
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "symkin", "identify", "panda", str(path), "--json"], check=True,
                   capture_output=True)
    print(f"symkin identify panda DATA.csv (ls, process start to exit): {time.perf_counter() - t0:.2f} s")
    del main
    return results


def base_parameters_timing():
    import robot_data
    from robot_data import ARMS

    import symkin
    from symkin.io.urdf import load_urdf_text
    print("\n== base_parameters() of a 7-DoF arm (a fresh robot: functions built, structure, coefficients)")
    out = {}
    t0 = time.perf_counter()
    B = symkin.load("panda").base_parameters()
    out["panda (built-in, exact)"] = time.perf_counter() - t0
    print(f"panda built-in (MDH, symbolic d1, d3, d5, a4, a5, a7): {out['panda (built-in, exact)']:.2f} s, "
          f"{B.count} base parameters, exact={B.exact}")
    for arm_id in ("panda", "xarm7"):
        _, rel, base, tip = next(a for a in ARMS if a[0] == arm_id)
        robot = load_urdf_text(robot_data.urdf(rel).read_text(), origin=rel, base=base, tip=tip)
        t0 = time.perf_counter()
        B = robot.base_parameters()
        out[arm_id] = time.perf_counter() - t0
        print(f"{arm_id} URDF (numeric geometry): {out[arm_id]:.2f} s, {B.count} base parameters")
    return out


def streaming_timing(rows, tmp, dask=True):
    import pyarrow as pa
    import pyarrow.parquet as pq

    import symkin
    from symkin import batch
    from symkin.identification import stream
    from symkin.identification.base_parameters import base_parameters
    print(f"\n== streaming identify ls: a Panda log of {rows:,} rows over 8 Parquet files")
    robot = symkin.load("panda")
    B = base_parameters(robot, numeric=True, exact=False)
    theta = B.numeric_values()
    ev = stream.regressor_rows(robot, B)
    Y = ev.rows
    rng = np.random.default_rng(0)
    files, per = [], rows // 8
    for k in range(8):
        q = rng.uniform(-2, 2, (per, 7))
        qd, qdd = rng.normal(size=(2, per, 7))
        T = np.concatenate([np.einsum("jkb,b->kj", Y(q[s:s + 4096], qd[s:s + 4096], qdd[s:s + 4096]), theta)
                            for s in range(0, per, 4096)]) + rng.normal(size=(per, 7)) * 0.01
        cols = {"t": (k * per + np.arange(per)) * 1e-3}
        for name, a in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", T)):
            for i in range(7):
                cols[f"{name}_{i + 1}"] = a[:, i]
        path = tmp / f"log{k}.parquet"
        pq.write_table(pa.table(cols), path)
        files.append(str(path))
    out = {}
    fit, info = stream.identify_log(robot, files, "ls")
    out["local"] = info.rows_per_s
    print(f"this machine: {info.rows_per_s:,.0f} rows/s ({info.seconds:.1f} s; evaluation backend {ev.backend})")
    import bench_stream
    from symkin.identification.block_sums import multiply_adds
    need, done = multiply_adds([len(ev.nz[j]) for j in ev.keep])
    numpy, clock = bench_stream.machine_peak()
    print(f"accumulation: the issue's 2 n b^2 = {2 * 7 * B.count ** 2 / 1e3:.1f} kflop per row; the structural zeros "
          f"and the symmetry leave {2 * need / 1e3:.1f} kflop ({2 * done / 1e3:.1f} executed by the C tiles); one core's "
          f"peak: NumPy 1024 x 1024 product {numpy:.1f} GFlop/s" + (f", clock {clock:.1f} GFlop/s" if clock else ""))
    print(f"streaming at {info.rows_per_s:,.0f} rows/s: {bench_stream.fraction(info.rows_per_s, (numpy, clock), done)}")
    if dask:
        _, dinfo = stream.identify_log(robot, files, "ls", dask="local:2")
        out["dask"] = dinfo.rows_per_s
        print(f"LocalCluster, 2 workers: {dinfo.rows_per_s:,.0f} rows/s ({dinfo.seconds:.1f} s including the "
              f"cluster's start and each worker's set-up)")
    t0 = time.perf_counter()
    n = batch.evaluate(robot, "tau", files, out=str(tmp / "tau.parquet"))
    out["eval"] = n / (time.perf_counter() - t0)
    print(f"eval tau --input: {out['eval']:,.0f} rows/s")
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--iterations", type=int, default=200000)
    p.add_argument("--samples", type=int, default=10000)
    p.add_argument("--skip-c", action="store_true", help="leave the C comparison out (no compiler, no harness)")
    p.add_argument("--stream-rows", type=int, default=400000)
    p.add_argument("--no-dask", action="store_true", help="leave the LocalCluster run out")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        ratio = None if args.skip_c else regressor_c(args.iterations, tmp)
        ident = identify_timing(args.samples, tmp)
        base = base_parameters_timing()
        streamed = streaming_timing(args.stream_rows, tmp, dask=not args.no_dask)
    print("\n== summary")
    if ratio is not None:
        print(f"regressor C / Pinocchio computeJointTorqueRegressor: {ratio:.2f} (target <= 0.5)")
    print(f"identify ls on {args.samples} Panda samples: {ident['ls'][1]:.2f} s warm, {ident['ls'][0]:.2f} s cold "
          f"(target < 2 s)")
    print(f"base_parameters() of the Panda: {max(base.values()):.2f} s at most (target < 10 s)")
    print(f"streaming identify ls from Parquet: {streamed['local']:,.0f} rows/s here"
          + (f", {streamed['dask']:,.0f} rows/s on 2 Dask workers" if "dask" in streamed else "")
          + f"; eval tau --input {streamed['eval']:,.0f} rows/s (goal 1,000,000 rows/s)")


if __name__ == "__main__":
    main()
