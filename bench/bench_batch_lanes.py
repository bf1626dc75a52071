"""The derivative batch kernels with one AVX2 vector per operation (4 lanes) and two (8 lanes on AVX2:
independent work for instruction-level parallelism), against the scalar loop and NAME_bench.

    python bench/bench_batch_lanes.py [--robot panda] [--states 20000] [--rounds 9]
                                      [--functions tau,rnea_derivatives,aba_derivatives,dqdd_dq,regressor]

bench_batch.export builds the export, NAME_bench and the scalar-loop / W=4 variants; here the same
batch file is compiled twice more with -DSYMKIN_GENERIC_VECTORS -mavx2 -mfma (the kernels' portable
vector code, no dispatch) and the base width set to 4 (g4) and 8 (g8: GCC splits each 64-byte
operation into two 256-bit ones). Every variant is called through its C batch entry point on the
same states, one thread, in interleaved rounds (each the best of 3 calls); the results are compared
with the scalar loop's. Numbers: bench/README.md. The load average is printed (shared machine).
"""
import argparse
import ctypes
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "bench"), str(ROOT / "tests"), str(ROOT)]
import bench_batch as bb

bb.CACHE = ROOT / "bench" / ".cache" / "batch_lanes"
p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--robot", default="panda")
p.add_argument("--states", type=int, default=20000)
p.add_argument("--rounds", type=int, default=9)
p.add_argument("--functions", default="tau,rnea_derivatives,aba_derivatives,dqdd_dq,regressor")
opts = p.parse_args()
FUNCS = opts.functions.split(",")
name = opts.robot
print("load average before", os.getloadavg(), flush=True)
out, wall, make_s = bb.export(name, FUNCS)
print("export", wall, "make", make_s, flush=True)
src = (out / f"{name}_batch.c").read_text()
old = "#elif defined(__AVX__)\n#define SK_W 4\n#define SK_BASE_W 4"
assert old in src
cc = shutil.which("cc") or "gcc"
libs = {}
for tag, w in (("g4", 4), ("g8", 8)):
    p = out / f"{name}_batch_{tag}.c"
    p.write_text(src.replace(old, f"#elif defined(__AVX__)\n#define SK_W {w}\n#define SK_BASE_W {w}"))
    t0 = time.time()
    subprocess.run([cc, "-O3", "-mavx2", "-mfma", "-DSYMKIN_GENERIC_VECTORS", "-fPIC", "-shared", "-pthread",
                    "-I", str(out), str(out / f"{name}.c"), str(p), "-o", str(out / f"lib{name}_{tag}.so"), "-lm"], check=True)
    print(tag, "build", round(time.time() - t0, 1), "s", flush=True)
scalar = bb.scalar_bench(out, name, 100000)
print("NAME_bench ns:", {k: scalar[k] for k in FUNCS if k in scalar}, flush=True)
variants = {v: ctypes.CDLL(str(out / f"lib{name}_{v}.so")) for v in ("scalar", "w4", "g4", "g8")}
variants["default"] = ctypes.CDLL(str(out / f"lib{name}.so"))
for v, l in variants.items():
    print(v, "lanes", l[f"{name}_batch_lanes"]())
from helpers import import_generated

import symkin

m = import_generated(out, name, "extension")
robot = symkin.load(name)
N = opts.states
rng = np.random.default_rng(1)
Q = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi), (N, robot.n))
V, A = rng.uniform(-2, 2, (2, N, robot.n))
for key in FUNCS:
    names, inputs, shapes, _ = m._FUNCTIONS[key]
    args = [Q, V, A][:len(names)]
    outs = {v: [np.empty((N,) + tuple(s)) for s in shapes] for v in variants}
    fns = {}
    for v, lib in variants.items():
        f = lib[f"{name}_{key}_batch"]
        f.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * (len(args) + len(shapes)) + [ctypes.c_int]
        f.restype = ctypes.c_long
        ptrs = [a.ctypes.data for a in args] + [o.ctypes.data for o in outs[v]]
        fns[v] = (lambda f, ptrs: lambda: f(N, *ptrs, 1))(f, ptrs)
        fns[v]()
    exact = {v: max(float(np.abs(a - b).max() / max(1.0, np.abs(b).max())) for a, b in zip(outs[v], outs["scalar"])) for v in variants}
    t = {v: [] for v in variants}
    for r in range(opts.rounds):
        for v, f in fns.items():
            t[v].append(bb.best_time(f, 3) / N * 1e9)
    t = {v: np.array(x) for v, x in t.items()}
    line = f"{key:<17} bench {scalar.get(key, float('nan')):7.0f} ns | " + " | ".join(f"{v} {x.min():6.0f}-{np.median(x):6.0f}" for v, x in t.items())
    ratio = " || vs scalar loop (per round min-max): " + ", ".join(f"{v} {np.min(t['scalar'] / x):.2f}-{np.max(t['scalar'] / x):.2f}" for v, x in t.items() if v != "scalar")
    ratio += " | vs NAME_bench best: " + ", ".join(f"{v} {scalar.get(key, np.nan) / x.min():.2f}" for v, x in t.items() if v != "scalar")
    print(line + ratio + " | max diff vs scalar " + ", ".join(f"{v} {e:.0e}" for v, e in exact.items() if v != "scalar"), flush=True)
print("load average after", os.getloadavg())
