"""Batch throughput of the generated code, states per second, next to Pinocchio in the same run.

    python bench/bench_batch.py [--robots panda,ur5] [--states 100000] [--threads 2] [--repeats 15]

For every exported function (fk, the Jacobians, M, tau, qdd and the derivative functions
rnea_derivatives, aba_derivatives, Minv by default), on N random states:

* scalar C: ``NAME_bench`` (``make bench``): the single-state C function in a tight loop over a
  pool of states that stay in L1 -- the throughput the batch kernels are measured against;
* scalar loop: ``NAME_<key>_batch`` built with ``-DSYMKIN_BATCH_SCALAR`` (the single-state function
  per state, the same N states, called through ctypes into reused arrays); W=4, W=2: the same
  with ``-DSYMKIN_BATCH_LANES=4`` / ``=2`` (what a CPU with AVX2 but no AVX-512, or neither, runs);
* SIMD: the Python module's batch call, ``NAME.tau(Q, V, A, threads=1)`` (fresh output arrays per
  call, as a user gets them), and with ``threads=T``; the same into reused arrays (``out=``: no
  allocation, no page faults -- glibc maps allocations above 32 MB afresh on every call); and
  ``dtype=np.float32``;
* Pinocchio: a Python loop over ``pinocchio.rnea`` & co. (on min(N, 5000) states), and
  ``pinocchio.rneaInParallel`` / ``abaInParallel`` (a ``ModelPool``, 1 and T threads) for tau / qdd.

Every time is the best of ``--repeats`` runs (the machine may be shared: the load average is
printed before and after). x1 and xT are SIMD and SIMD+T over scalar C.
"""
from __future__ import annotations

import argparse
import ctypes
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from timing import best

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "bench" / ".cache" / "batch"
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

FUNCTIONS = ("fk", "jacobian", "M", "tau", "qdd", "rnea_derivatives", "aba_derivatives", "Minv")


def export(robot_name, functions):
    """Export ``robot_name`` (C and Python) into the cache, build NAME_bench and the batch variants."""
    out = CACHE / robot_name
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "symkin", "export", robot_name, "--out", str(out),
                           "--target", "c,python", "--functions", ",".join(functions)],
                          capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    if proc.returncode:
        raise SystemExit(proc.stderr)
    wall = time.perf_counter() - t0
    make = re.search(r"\(([\d.]+) s of", proc.stdout)
    subprocess.run(["make", "-s", "-C", str(out), "bench"], check=True)
    # the same sources with the scalar loop, and the narrower kernels, behind the batch API
    cc = os.environ.get("CC") or shutil.which("cc") or "gcc"
    for suffix, flag in (("scalar", "-DSYMKIN_BATCH_SCALAR"), ("w4", "-DSYMKIN_BATCH_LANES=4"),
                         ("w2", "-DSYMKIN_BATCH_LANES=2")):
        subprocess.run([cc, "-O3", flag, "-fPIC", "-shared", "-pthread", str(out / f"{robot_name}.c"),
                        str(out / f"{robot_name}_batch.c"), "-o", str(out / f"lib{robot_name}_{suffix}.so"), "-lm"],
                       check=True)
    return out, wall, float(make.group(1)) if make else float("nan")


def scalar_bench(out, name, iterations, runs=3):
    """ns per call of every function: the best of ``runs`` runs of NAME_bench (each the best of its windows)."""
    from bench_codegen import parse_table
    fastest = {}
    for _ in range(runs):
        text = subprocess.run([str(out / f"{name}_bench"), str(iterations)], capture_output=True, text=True,
                              check=True).stdout
        for key, ns in parse_table(text).items():
            fastest[key] = min(fastest.get(key, ns), ns)
    return fastest


def pinocchio_calls(pin, model, data, key, tip_frame):
    """A function of (q, v, a) doing Pinocchio's computation of ``key`` for one state, or None."""
    fid = model.getFrameId(tip_frame)
    table = {
        "fk": lambda q, v, a: (pin.framesForwardKinematics(model, data, q), data.oMf[fid]),
        "jacobian_base": lambda q, v, a: pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED),
        "jacobian_space": lambda q, v, a: pin.computeFrameJacobian(model, data, q, fid, pin.WORLD),
        "jacobian_body": lambda q, v, a: pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL),
        "M": lambda q, v, a: pin.crba(model, data, q),
        "C": lambda q, v, a: pin.computeCoriolisMatrix(model, data, q, v),
        "g": lambda q, v, a: pin.computeGeneralizedGravity(model, data, q),
        "tau": lambda q, v, a: pin.rnea(model, data, q, v, a),
        "qdd": lambda q, v, a: pin.aba(model, data, q, v, a),
        "Minv": lambda q, v, a: pin.computeMinverse(model, data, q),
        "rnea_derivatives": lambda q, v, a: pin.computeRNEADerivatives(model, data, q, v, a),
        "aba_derivatives": lambda q, v, a: pin.computeABADerivatives(model, data, q, v, a),
    }
    return table.get(key)


def run(robot_name, n_states, threads, repeats, iterations, functions):
    import pinocchio as pin
    import symkin
    from bench_codegen import URDFS, pinocchio_model
    from helpers import import_generated
    robot = symkin.load(robot_name)
    out, wall, make_s = export(robot_name, functions)
    scalar = scalar_bench(out, robot_name, iterations)
    m = import_generated(out, robot_name, "extension")
    lib = ctypes.CDLL(str(out / f"lib{robot_name}.so"))
    variants = {v: ctypes.CDLL(str(out / f"lib{robot_name}_{v}.so")) for v in ("scalar", "w4", "w2")}
    lanes = lib[f"{robot_name}_batch_lanes"]()
    rng = np.random.default_rng(1)
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    Q = rng.uniform(lo, hi, (n_states, robot.n))
    V, A = rng.uniform(-2, 2, (2, n_states, robot.n))
    ins = [Q, V, A]
    ins32 = [x.astype(np.float32) for x in ins]
    model = pinocchio_model(robot, robot_name)
    data = model.createData()
    tip = URDFS[robot_name][1]
    n_loop = min(n_states, 5000)
    print(f"\n== {robot_name} ({robot.n} joints), {n_states} states, W = {lanes} lanes, T = {threads} threads; "
          f"export {wall:.1f} s wall (make {make_s:.1f} s)")
    print("M states/s (scalar C = NAME_bench; x1, xT = SIMD, SIMD+T over scalar C)")
    print(f"{'function':<17}{'scalar C':>9}{'sc.loop':>9}{'W=2':>7}{'W=4':>7}{'SIMD':>8}{'SIMD+T':>8}{'out=':>8}"
          f"{'out=+T':>8}{'f32':>8}{'x1':>7}{'xT':>7}{'pin loop':>9}{'pin par':>8}{'parT':>8}")
    rows = {}
    for key, (names, inputs, shapes, _doc) in m._FUNCTIONS.items():
        if key not in scalar:
            continue
        n_in = len(names)
        args, args32 = ins[:n_in], ins32[:n_in]
        f = getattr(m, key)
        outs = tuple(np.empty((n_states,) + tuple(s)) for s in shapes)
        given = outs[0] if len(outs) == 1 else outs
        through = {}
        for v, vlib in variants.items():
            vfun = vlib[f"{robot_name}_{key}_batch"]
            vfun.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * (n_in + len(outs)) + [ctypes.c_int]
            vfun.restype = ctypes.c_long
            pointers = [a.ctypes.data for a in args] + [o.ctypes.data for o in outs]
            through[v] = n_states / best(lambda: vfun(n_states, *pointers, 1), max(3, repeats // 3)) / 1e6
        t1 = best(lambda: f(*args, threads=1), repeats)
        tT = best(lambda: f(*args, threads=threads), repeats)
        t32 = best(lambda: f(*args32, threads=1, dtype=np.float32), repeats)
        o1 = best(lambda: f(*args, threads=1, out=given), repeats)
        oT = best(lambda: f(*args, threads=threads, out=given), repeats)
        call = pinocchio_calls(pin, model, data, key, tip)
        pin_loop = pin_par = pin_parT = float("nan")
        if call is not None:
            def loop():
                for k in range(n_loop):
                    call(Q[k], V[k], A[k])
            pin_loop = n_loop / best(loop, 3) / 1e6
        if key in ("tau", "qdd"):
            pool = pin.ModelPool(model, max(threads, 1))
            qT, vT, aT = (np.asfortranarray(x.T) for x in (Q, V, A))
            res = np.asfortranarray(np.empty((robot.n, n_states)))
            par = pin.rneaInParallel if key == "tau" else pin.abaInParallel
            pin_par = n_states / best(lambda: par(1, pool, qT, vT, aT, res), repeats) / 1e6
            pin_parT = n_states / best(lambda: par(threads, pool, qT, vT, aT, res), repeats) / 1e6
        r = rows[key] = dict(scalar=1e3 / scalar[key], loop=through["scalar"], w2=through["w2"], w4=through["w4"],
                             simd=n_states / t1 / 1e6, simdT=n_states / tT / 1e6, out=n_states / o1 / 1e6,
                             outT=n_states / oT / 1e6, f32=n_states / t32 / 1e6, pin_loop=pin_loop,
                             pin_par=pin_par, pin_parT=pin_parT)
        print(f"{key:<17}{r['scalar']:>9.2f}{r['loop']:>9.2f}{r['w2']:>7.2f}{r['w4']:>7.2f}{r['simd']:>8.2f}"
              f"{r['simdT']:>8.2f}{r['out']:>8.2f}{r['outT']:>8.2f}{r['f32']:>8.2f}"
              f"{r['simd'] / r['scalar']:>7.2f}{r['simdT'] / r['scalar']:>7.2f}"
              f"{pin_loop:>9.3f}{pin_par:>8.2f}{pin_parT:>8.2f}", flush=True)
    # agreement with Pinocchio (tau: rigid body + the spec's friction) and with the single-state path
    k = min(1000, n_states)
    tau = m.tau(Q[:k], V[:k], A[:k], threads=threads)
    friction = np.array([float(j.viscous) for j in robot.joints]) * V[:k] + \
        np.array([float(j.coulomb) for j in robot.joints]) * np.sign(V[:k])
    ref = np.stack([pin.rnea(model, data, Q[i], V[i], A[i]) for i in range(k)]) + friction
    single = np.stack([m.tau(Q[i], V[i], A[i]) for i in range(k)])
    print(f"tau, {k} states: max |batch - Pinocchio| {np.abs(tau - ref).max():.1e}, "
          f"max |batch - single-state C| {np.abs(tau - single).max():.1e}")
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", default="panda,ur5")
    p.add_argument("--states", type=int, default=100000)
    p.add_argument("--threads", type=int, default=2, help="T: the threads of the SIMD+T and Pinocchio columns")
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--iterations", type=int, default=200000, help="NAME_bench iterations per run (best of 3 runs)")
    p.add_argument("--functions", default=",".join(FUNCTIONS), help="the export's functions (default: %(default)s)")
    args = p.parse_args(argv)
    functions = [f.strip() for f in args.functions.split(",") if f.strip()]
    cpu = ""
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"machine: {cpu or 'unknown CPU'}, {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}; "
          f"generated C built with the Makefile's -O3 (no -march)")
    CACHE.mkdir(parents=True, exist_ok=True)
    (CACHE.parent / ".gitignore").write_text("*\n")
    for name in args.robots.split(","):
        run(name.strip(), args.states, args.threads, args.repeats, args.iterations, functions)
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
