"""The JAX and PyTorch targets against ADAM, frax and symkin's own C batch: Panda tau, M, qdd, rnea_derivatives.

    python bench/bench_learning.py [--batches 1,1000,100000] [--functions tau,M,qdd,rnea_derivatives]
                                   [--repeats 5] [--no-torch] [--no-adam] [--no-frax] [--no-compile-torch]
                                   [--no-multi-output-fusion]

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
* frax JAX (``pip install frax``, 0.1.0 here): ``jax.jit(jax.vmap(...))`` of ``frax.Robot(URDF)``'s
  ``mass_matrix``, ``rnea`` (with gravity), ``forward_dynamics`` and ``jax.jacfwd`` of ``rnea``;
* symkin C batch: the exported Python module's batch call, ``NAME.tau(Q, V, A, threads=1)``
  (vector kernels, one thread).

Inputs are made as each library's arrays once, outside the timed calls. The JAX/C ratio is also
taken per round (``--repeats`` rounds, JAX and C interleaved, each the
best of 3 calls) and printed as its range. XLA_FLAGS gets the flag the JAX module names
(``XLA_FLAGS_CPU``: XLA:CPU's multi-output fusion) unless ``--no-multi-output-fusion``; the compiled
XLA's fusion and instruction counts are printed.

Values are checked against each other before timing (max abs difference printed). CPU only here;
the load average is printed (the machine may be shared).
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

from timing import best

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "bench" / ".cache" / "learning"
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

GRAVITY = 9.81
#: the flag of the generated JAX modules' XLA_FLAGS_CPU (templates/array_module.py.j2)
XLA_FLAGS_CPU = "--xla_backend_extra_options=xla_cpu_use_multi_output_fusion=true"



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


def hlo_structure(f, args):
    """``(fusions, instructions, while loops)`` of XLA's compiled ``f(*args)``: the top-level fusions of the
    entry computation and of the loop body (each writes its outputs to memory), every instruction."""
    text = f.lower(*args).compile().as_text()
    entry = text[text.index("ENTRY"):]
    loops = entry.count(" while(")
    body = 0
    for m in re.finditer(r"body=%([\w.\-]+)", entry):
        start = text.index("\n%" + m.group(1) + " ")
        body += text[start:text.index("\n}", start)].count(" fusion(")
    return entry.count(" fusion(") + body, text.count(" = "), loops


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


# ----------------------------------------------------------------------------- frax


def frax_jax(urdf, functions):
    """frax (``pip install frax``: JAX, vectorised spatial algebra in the world frame) on the same URDF, one
    state per call, batched as ``jax.jit(jax.vmap(...))``; gravity 9.81 as frax's own ``gravity_vector``;
    ``rnea_derivatives`` as ``jax.jacfwd`` of its ``rnea`` (frax has no analytic derivatives) and its ``M``."""
    import warnings

    import jax
    import jax.numpy as jnp
    with warnings.catch_warnings():            # frax warns at import about CPU settings it would prefer
        warnings.simplefilter("ignore")
        import frax
    fr = frax.Robot(str(urdf))
    gravity = jnp.array([0.0, 0.0, GRAVITY, 0.0, 0.0, 0.0])

    def tau(q, qd, qdd):
        return fr.rnea(q, qd, qdd, gravity, None)

    def rnea_derivatives(q, qd, qdd):
        dq, dqd = jax.jacfwd(tau, argnums=(0, 1))(q, qd, qdd)
        return dq, dqd, fr.mass_matrix(q)

    table = dict(M=fr.mass_matrix, tau=tau, qdd=lambda q, qd, t: fr.forward_dynamics(q, qd, t, None),
                 rnea_derivatives=rnea_derivatives)
    return {k: jax.jit(jax.vmap(table[k])) for k in functions if k in table}


# ----------------------------------------------------------------------------- main


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batches", default="1,1000,100000")
    p.add_argument("--functions", default="tau,M,qdd,rnea_derivatives")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--no-torch", action="store_true")
    p.add_argument("--no-adam", action="store_true")
    p.add_argument("--no-frax", action="store_true")
    p.add_argument("--no-compile-torch", action="store_true", help="eager PyTorch only (Inductor compiles take minutes)")
    p.add_argument("--torch-compile", default="tau,M,qdd,rnea_derivatives",
                   help="the functions to torch.compile (Inductor; minutes for the large ones)")
    p.add_argument("--no-multi-output-fusion", action="store_true",
                   help="leave out the XLA:CPU flag the JAX module names (XLA_FLAGS_CPU): XLA's default fusion")
    args = p.parse_args(argv)
    if not args.no_multi_output_fusion:       # read by XLA when JAX starts its CPU backend: before importing jax
        os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " " + XLA_FLAGS_CPU).strip()
    print(f"XLA_FLAGS={os.environ.get('XLA_FLAGS', '')!r}")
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
    # tau too: the torques of the qdd rows are the C's tau of the random states
    export(robot, out, targets=["c", "python"], functions=list(dict.fromkeys(functions + ["tau"])), name="panda_arm")
    sys.path.insert(0, str(out))
    import panda_arm as cmod

    columns = {}
    compile_s = {}
    # symkin JAX
    structure = {}
    for name in functions:
        f = jax.jit(robot.jax(name))
        Q, V, A = states(1000)
        t0 = time.perf_counter()
        jax.block_until_ready(f(*args_of(name, Q, V, A, A)))
        compile_s[("symkin JAX", name)] = time.perf_counter() - t0
        columns.setdefault("symkin JAX (jit)", {})[name] = f
        for n in (1000, 100000):
            structure[(name, n)] = hlo_structure(f, [np.zeros((n, 7))] * len(args_of(name, Q, V, A, A)))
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
    if not args.no_frax:
        try:
            columns["frax JAX (jit vmap)"] = frax_jax(urdf, functions)
        except ImportError as exc:
            print(f"frax: not installed ({exc}); pip install frax")
    columns["symkin C batch (1 thread)"] = {k: (lambda k: lambda *a: getattr(cmod, k)(*a, threads=1))(k)
                                            for k in functions}

    def prepare(col, name, Q, V, A, T):
        """The inputs as each library's arrays, made once, outside the timed calls."""
        if "torch" in col:
            import torch
            return [torch.from_numpy(x) for x in args_of(name, Q, V, A, T)]
        if "JAX" in col:
            return [jax.block_until_ready(jax.numpy.asarray(x)) for x in args_of(name, Q, V, A, T)]
        return args_of(name, Q, V, A, T)

    def call(col, f, a):
        if "torch" in col:
            import torch
            with torch.no_grad():
                return f(*a)
        if "JAX" in col:
            return jax.block_until_ready(f(*a))
        return f(*a)

    print("compile times (first call, 1000 states):")
    for (who, name), s in compile_s.items():
        print(f"  {who:<14} {name:<18} {s:.1f} s", flush=True)
    print("compiled XLA (symkin JAX): top-level fusions, fused instructions, while loops (blocks)")
    for (name, n), (fusions, instructions, loops) in structure.items():
        print(f"  {name:<18} N={n:<7} {fusions:>4} fusions {instructions:>6} instructions {loops} while", flush=True)
    print("\nPanda (example-robot-data, no fingers, 7 joints), float64; us per call (ns per state)")
    header = ["function", "N"] + list(columns) + ["JAX / C (rounds)"]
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
                a = prepare(col, name, Q, V, A, T)
                y = first(call(col, f, a))
                y = y.numpy() if hasattr(y, "numpy") and not isinstance(y, np.ndarray) else np.asarray(y)
                diff = float(np.abs(y.reshape(ref.shape) - ref).max() / max(1.0, np.abs(ref).max()))
                reps = args.repeats if n < 100000 else max(2, args.repeats // 2)
                t = best(lambda: call(col, f, a), reps)
                row.append(f"{t * 1e6:.0f} ({t / n * 1e9:.0f})" + ("" if diff < 1e-6 else f" diff {diff:.1e}"))
            # JAX / C: per round (rounds interleaved, each the best of 3 calls), the range over the rounds
            jf, cf = columns["symkin JAX (jit)"].get(name), columns["symkin C batch (1 thread)"][name]
            if jf is not None:
                ja, ca = prepare("JAX", name, Q, V, A, T), prepare("C", name, Q, V, A, T)
                ratios = [best(lambda: call("JAX", jf, ja), 3) / best(lambda: call("C", cf, ca), 3)
                          for _ in range(args.repeats)]
                row.append(f"{min(ratios):.1f}-{max(ratios):.1f}x")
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
