"""The JAX and PyTorch targets against ADAM and symkin's own C batch: Panda tau, M, qdd, rnea_derivatives.

    python bench/bench_learning.py [--batches 1,1000,100000] [--functions tau,M,qdd,rnea_derivatives]
                                   [--repeats 5] [--no-torch] [--no-adam] [--no-compile-torch]

The robot is the Panda of example-robot-data's URDF without its two finger joints (ADAM 0.5 cannot
build the prismatic fingers' motion subspace), loaded by symkin (``without_friction``: ADAM has no
friction model) and by ADAM (``adam-robotics``, floating-base algorithms: the fixed-base quantities
are the joint blocks, ``qdd`` the solve ``M_jj \\ (tau - h_j)``, ``rnea_derivatives`` ``jax.jacfwd``
of its ``tau``), with the same gravity (9.81). For each function and batch of N random states, the
best of ``--repeats`` runs, in microseconds per call and ns per state:

* symkin JAX: ``jax.jit(robot.jax(name))`` (float64); its compile time (trace + XLA) is printed;
* symkin PyTorch: ``torch.compile(robot.torch(name), dynamic=True)`` (Inductor, float64; one compile
  for every N), and eager PyTorch;
* ADAM JAX: ``jax.jit(jax.vmap(...))`` of ``KinDynComputations`` (when it runs with the installed JAX);
  ADAM PyTorch: ``KinDynComputationsBatch`` (float64; batches up to 1,000 only: it takes ~7 ms per state);
* symkin C batch: the exported Python module's batch call, ``NAME.tau(Q, V, A, threads=1)``
  (vector kernels, one thread).

Values are checked against each other before timing (max abs difference printed). CPU only here;
the load average is printed (the machine may be shared).
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "bench" / ".cache" / "learning"
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

GRAVITY = 9.81


def best(fn, repeats):
    out = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out


def panda_arm_urdf() -> Path:
    """example-robot-data's Panda with the finger joints and links removed (written into the cache)."""
    import robot_data
    root = ET.fromstring(robot_data.urdf("panda_description/urdf/panda.urdf").read_text(encoding="utf-8"))
    for j in list(root.findall("joint")):
        if j.get("type") == "prismatic":
            child = j.find("child").get("link")
            root.remove(j)
            for link in root.findall("link"):
                if link.get("name") == child:
                    root.remove(link)
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / "panda_arm.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"), encoding="utf-8")
    return path


def states(n, seed=0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-1.5, 1.5, (n, 7)), rng.uniform(-1, 1, (n, 7)), rng.uniform(-1, 1, (n, 7)))


def args_of(name, Q, V, A, tau):
    return (Q,) if name == "M" else (Q, V, tau) if name == "qdd" else (Q, V, A)


def first(y):
    return y[0] if isinstance(y, (tuple, list)) else y


# ----------------------------------------------------------------------------- ADAM


def adam_jax(urdf, functions):
    import jax
    import jax.numpy as jnp
    import adam.jax as aj
    kd = aj.KinDynComputations(str(urdf), [f"panda_joint{i}" for i in range(1, 8)],
                               gravity=jnp.array([0, 0, -GRAVITY, 0, 0, 0]))
    H, z6 = jnp.eye(4), jnp.zeros(6)

    def M(q):
        return kd.mass_matrix(H, q)[6:, 6:]

    def tau(q, qd, qdd):
        return M(q) @ qdd + kd.bias_force(H, q, z6, qd)[6:]

    def qdd(q, qd, t):
        return jnp.linalg.solve(M(q), t - kd.bias_force(H, q, z6, qd)[6:])

    def rnea_derivatives(q, qd, qdd):
        dq, dqd = jax.jacfwd(tau, argnums=(0, 1))(q, qd, qdd)
        return dq, dqd, M(q)

    table = dict(M=M, tau=tau, qdd=qdd, rnea_derivatives=rnea_derivatives)
    return {k: jax.jit(jax.vmap(table[k])) for k in functions}


def adam_torch(urdf, functions):
    import torch
    import adam.pytorch as ap
    kb = ap.KinDynComputationsBatch(str(urdf), [f"panda_joint{i}" for i in range(1, 8)], dtype=torch.float64,
                                    gravity=torch.tensor([0, 0, -GRAVITY, 0, 0, 0], dtype=torch.float64))

    def H(q):
        return torch.eye(4, dtype=q.dtype).expand(q.shape[0], 4, 4)

    def M(q):
        return kb.mass_matrix(H(q), q).reshape(q.shape[0], 13, 13)[:, 6:, 6:]     # N = 1 comes back squeezed

    def h(q, qd):
        return kb.bias_force(H(q), q, torch.zeros(q.shape[0], 6, dtype=q.dtype), qd).reshape(q.shape[0], 13)[:, 6:]

    def tau(q, qd, qdd):
        return (M(q) @ qdd[..., None])[..., 0] + h(q, qd)

    def qdd(q, qd, t):
        return torch.linalg.solve(M(q), t - h(q, qd))

    table = dict(M=M, tau=tau, qdd=qdd)
    return {k: table[k] for k in functions if k in table}


# ----------------------------------------------------------------------------- main


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batches", default="1,1000,100000")
    p.add_argument("--functions", default="tau,M,qdd,rnea_derivatives")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--no-torch", action="store_true")
    p.add_argument("--no-adam", action="store_true")
    p.add_argument("--no-compile-torch", action="store_true", help="eager PyTorch only (Inductor compiles take minutes)")
    p.add_argument("--torch-compile", default="tau,M,qdd,rnea_derivatives",
                   help="the functions to torch.compile (Inductor; minutes for the large ones)")
    args = p.parse_args(argv)
    batches = [int(b) for b in args.batches.split(",")]
    functions = args.functions.split(",")
    print(f"load average before: {os.getloadavg()}")

    import jax
    jax.config.update("jax_enable_x64", True)
    import symkin
    from symkin.codegen.export import export
    urdf = panda_arm_urdf()
    robot = symkin.load(str(urdf)).without_friction()
    out = CACHE / "c"
    shutil.rmtree(out, ignore_errors=True)
    export(robot, out, targets=["c", "python"], functions=functions, name="panda_arm")
    sys.path.insert(0, str(out))
    import panda_arm as cmod

    columns = {}
    compile_s = {}
    # symkin JAX
    for name in functions:
        f = jax.jit(robot.jax(name))
        Q, V, A = states(1000)
        t0 = time.perf_counter()
        jax.block_until_ready(f(*args_of(name, Q, V, A, A)))
        compile_s[("symkin JAX", name)] = time.perf_counter() - t0
        columns.setdefault("symkin JAX (jit)", {})[name] = f
    if not args.no_torch:
        import torch
        for name in functions:
            eager = robot.torch(name)
            columns.setdefault("symkin torch (eager)", {})[name] = eager
            if not args.no_compile_torch and name in args.torch_compile.split(","):
                f = torch.compile(eager, dynamic=True)
                Q, V, A = [torch.from_numpy(x) for x in states(1000)]
                t0 = time.perf_counter()
                f(*args_of(name, Q, V, A, A))
                compile_s[("symkin torch", name)] = time.perf_counter() - t0
                columns.setdefault("symkin torch (compiled)", {})[name] = f
    if not args.no_adam:
        try:
            columns["ADAM JAX (jit vmap)"] = adam_jax(urdf, functions)
            jax.block_until_ready(columns["ADAM JAX (jit vmap)"][functions[0]](*args_of(functions[0], *states(2), states(2)[2])))
        except Exception as exc:       # ADAM pins jax<=0.6
            columns.pop("ADAM JAX (jit vmap)", None)
            print(f"ADAM JAX: does not run here ({type(exc).__name__}: {str(exc).splitlines()[0][:160]})")
        if not args.no_torch:
            try:
                columns["ADAM torch (batch)"] = adam_torch(urdf, functions)
            except Exception as exc:
                print(f"ADAM torch: does not run here ({type(exc).__name__}: {str(exc).splitlines()[0][:160]})")
    columns["symkin C batch (1 thread)"] = {k: (lambda k: lambda *a: getattr(cmod, k)(*a, threads=1))(k)
                                            for k in functions}

    def call(col, name, f, Q, V, A, T):
        if "torch" in col:
            import torch
            a = [torch.from_numpy(x) for x in args_of(name, Q, V, A, T)]
            with torch.no_grad():
                return f(*a)
        if "JAX" in col:
            a = [jax.numpy.asarray(x) for x in args_of(name, Q, V, A, T)]
            return jax.block_until_ready(f(*a))
        return f(*args_of(name, Q, V, A, T))

    print("compile times (first call, 1000 states):")
    for (who, name), s in compile_s.items():
        print(f"  {who:<14} {name:<18} {s:.1f} s", flush=True)
    print("\nPanda (example-robot-data, no fingers, 7 joints), float64; us per call (ns per state)")
    header = ["function", "N"] + list(columns)
    print(" | ".join(header), flush=True)
    rows = []
    for name in functions:
        for n in batches:
            Q, V, A = states(n, seed=n)
            T = cmod.tau(Q, V, A)
            ref = first(cmod.__dict__[name](*args_of(name, Q, V, A, T)))
            row = [name, str(n)]
            for col, fs in columns.items():
                if name not in fs or (n > 1000 and col.startswith("ADAM torch")):    # ~7 ms per state
                    row.append("-")
                    continue
                f = fs[name]
                y = first(call(col, name, f, Q, V, A, T))
                y = y.numpy() if hasattr(y, "numpy") and not isinstance(y, np.ndarray) else np.asarray(y)
                diff = float(np.abs(y.reshape(ref.shape) - ref).max() / max(1.0, np.abs(ref).max()))
                reps = args.repeats if n < 100000 else max(2, args.repeats // 2)
                t = best(lambda: call(col, name, f, Q, V, A, T), reps)
                row.append(f"{t * 1e6:.0f} ({t / n * 1e9:.0f})" + ("" if diff < 1e-6 else f" diff {diff:.1e}"))
            rows.append(row)
            print(" | ".join(row), flush=True)
    print()
    widths = [max(len(r[i]) for r in rows + [header]) for i in range(len(header))]
    print(" | ".join(h.ljust(w) for h, w in zip(header, widths)))
    for r in rows:
        print(" | ".join(c.ljust(w) for c, w in zip(r, widths)))
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
