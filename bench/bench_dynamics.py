"""Dynamics benchmark: SX size, build time and call time of symkin's functions vs Pinocchio.

    python bench/bench_dynamics.py                # Panda (URDF to panda_link8) + SymPy timings
    python bench/bench_dynamics.py --sympy-timeout 120 --panda-sympy
    python bench/bench_dynamics.py --json out.json

Reported, in one run:

* SX instruction counts (``Function.n_instructions()``) of the recursive functions
  ``M`` (CRBA), ``C`` (Echeandia-Wensing recursion), ``g``, ``tau`` (RNEA), ``qdd`` (CRBA + LDL^T)
  and of the Euler-Lagrange ones (``method="lagrange"``), against the issue's goals
  (tau <= 1000, M <= 1500, C <= 3000, qdd <= 3000);
* build time of every Panda function from a freshly loaded robot (median of repeats; the
  goal is all five together <= 0.2 s);
* call time from Python of the CasADi ``Function`` (``f(q, ...)``, DM in/out) and of
  ``robot.numeric`` (preallocated buffers) vs Pinocchio's Python ``rnea``, ``crba``,
  ``computeCoriolisMatrix``, ``aba``, ``computeGeneralizedGravity`` on the same model and states;
* the SymPy path (symbolic parameters kept): M, C, g of planar3r, scara, puma560, ur5
  (and the Panda with ``--panda-sympy``), recursive (default) and Euler-Lagrange, each with a timeout.
"""
from __future__ import annotations

import argparse
import json
import signal
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import symkin  # noqa: E402
from symkin.io.urdf import load_urdf_text  # noqa: E402

import robot_data  # noqa: E402

PANDA = ("panda_description/urdf/panda.urdf", "panda_link8")
GOALS = {"tau": 1000, "M": 1500, "C": 3000, "qdd": 3000}
QUANTITIES = ("M", "C", "g", "tau", "qdd")


def load_panda():
    text = (robot_data.robots_dir() / PANDA[0]).read_text()
    return text, load_urdf_text(text, origin=PANDA[0], tip=PANDA[1])


def build_times(text, repeats):
    per = {k: [] for k in QUANTITIES}
    total = []
    for _ in range(repeats):
        robot = load_urdf_text(text, origin=PANDA[0], tip=PANDA[1])
        t0 = time.perf_counter()
        for k in QUANTITIES:
            t = time.perf_counter()
            robot.function(k)
            per[k].append(time.perf_counter() - t)
        total.append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in per.items()}, statistics.median(total)


def timeit(fn, n=2000):
    """Median over 5 batches of the mean time per call (seconds)."""
    fn()
    out = []
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t) / n)
    return statistics.median(out)


def call_times(text, robot, n_calls):
    rng = np.random.default_rng(1)
    n = robot.n
    q, qd, qdd, tau = (rng.uniform(-1, 1, n) for _ in range(4))
    f = {k: robot.function(k) for k in QUANTITIES}
    rows = {
        "tau": timeit(lambda: f["tau"](q, qd, qdd), n_calls),
        "M": timeit(lambda: f["M"](q), n_calls),
        "C": timeit(lambda: f["C"](q, qd), n_calls),
        "qdd": timeit(lambda: f["qdd"](q, qd, tau), n_calls),
        "g": timeit(lambda: f["g"](q), n_calls),
    }
    fast = {}
    if hasattr(robot, "numeric"):
        try:
            nf = {k: robot.numeric(k) for k in QUANTITIES}
            fast = {
                "tau": timeit(lambda: nf["tau"](q, qd, qdd), n_calls),
                "M": timeit(lambda: nf["M"](q), n_calls),
                "C": timeit(lambda: nf["C"](q, qd), n_calls),
                "qdd": timeit(lambda: nf["qdd"](q, qd, tau), n_calls),
                "g": timeit(lambda: nf["g"](q), n_calls),
            }
        except Exception as exc:  # an optional fast path of another module
            print(f"(robot.numeric unavailable: {exc})")
    pin_rows = {}
    try:
        import pinocchio as pin
        model = robot_data.reduced_pinocchio_model(text, None, robot.tips)
        model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
        data = model.createData()
        pin_rows = {
            "tau": timeit(lambda: pin.rnea(model, data, q, qd, qdd), n_calls),
            "M": timeit(lambda: pin.crba(model, data, q), n_calls),
            "C": timeit(lambda: pin.computeCoriolisMatrix(model, data, q, qd), n_calls),
            "qdd": timeit(lambda: pin.aba(model, data, q, qd, tau), n_calls),
            "g": timeit(lambda: pin.computeGeneralizedGravity(model, data, q), n_calls),
        }
    except ImportError:
        print("(pinocchio not installed: no reference timings)")
    return rows, fast, pin_rows


class Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise Timeout()


def sympy_times(names, timeout):
    signal.signal(signal.SIGALRM, _alarm)
    out = {}
    for name in names:
        for method in ("rnea", "lagrange"):
            robot = symkin.load(name)
            row = {}
            signal.alarm(int(timeout))
            t0 = time.perf_counter()
            try:
                for what in ("mass_matrix", "gravity_vector", "coriolis_matrix"):
                    t = time.perf_counter()
                    getattr(robot, what)(method=method)
                    row[what] = time.perf_counter() - t
                row["total"] = time.perf_counter() - t0
            except Timeout:
                row["total"] = None
            finally:
                signal.alarm(0)
            out[f"{name}/{method}"] = row
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="fresh builds of the Panda functions")
    ap.add_argument("--calls", type=int, default=2000, help="calls per timing batch")
    ap.add_argument("--sympy-timeout", type=float, default=60.0, help="seconds per robot and method")
    ap.add_argument("--panda-sympy", action="store_true", help="also time the Panda's SymPy dynamics")
    ap.add_argument("--no-sympy", action="store_true")
    ap.add_argument("--json", help="write the numbers to this file")
    args = ap.parse_args(argv)

    if robot_data.robots_dir() is None:
        sys.exit("example-robot-data is not installed")
    text, robot = load_panda()
    result = {"robot": f"panda (URDF to {PANDA[1]}, {robot.n} joints)"}

    print(f"== {result['robot']}: SX instruction counts")
    counts = {}
    for k in QUANTITIES:
        fast = robot.function(k).n_instructions()
        slow = robot.function(k, method="lagrange").n_instructions()
        counts[k] = {"recursive": fast, "lagrange": slow}
        goal = GOALS.get(k)
        mark = "" if goal is None else f"  goal <= {goal}: {'ok' if fast <= goal else 'MISSED'}"
        print(f"  {k:4s} recursive {fast:6d}   lagrange {slow:7d}{mark}")
    aba = robot.function("qdd", method="aba").n_instructions()
    counts["qdd_aba"] = {"recursive": aba}
    print(f"  qdd  articulated-body algorithm (method='aba') {aba}")
    result["instructions"] = counts

    per, total = build_times(text, args.repeats)
    print(f"== build time from a fresh robot (median of {args.repeats})")
    for k, v in per.items():
        print(f"  {k:4s} {v * 1e3:7.1f} ms")
    print(f"  all  {total * 1e3:7.1f} ms   goal <= 200 ms: {'ok' if total <= 0.2 else 'MISSED'}")
    result["build_s"] = {**per, "all": total}

    rows, fast, pin_rows = call_times(text, robot, args.calls)
    names = {"tau": "rnea", "M": "crba", "C": "computeCoriolisMatrix", "qdd": "aba",
             "g": "computeGeneralizedGravity"}
    print("== call time from Python, microseconds (CasADi Function | robot.numeric | Pinocchio)")
    for k in ("tau", "M", "C", "qdd", "g"):
        a = rows[k] * 1e6
        b = f"{fast[k] * 1e6:7.2f}" if k in fast else "      -"
        c = f"{pin_rows[k] * 1e6:7.2f} ({names[k]})" if k in pin_rows else "-"
        ratio = f"  Function/Pinocchio {rows[k] / pin_rows[k]:.2f}" if k in pin_rows else ""
        print(f"  {k:4s} {a:7.2f} | {b} | {c}{ratio}")
    result["call_us"] = {"function": {k: v * 1e6 for k, v in rows.items()},
                         "numeric": {k: v * 1e6 for k, v in fast.items()},
                         "pinocchio": {k: v * 1e6 for k, v in pin_rows.items()}}

    if not args.no_sympy:
        names_sym = ["planar3r", "scara", "puma560", "ur5"] + (["panda"] if args.panda_sympy else [])
        print(f"== SymPy path, symbolic parameters kept (timeout {args.sympy_timeout:g} s)")
        st = sympy_times(names_sym, args.sympy_timeout)
        for key, row in st.items():
            if row.get("total") is None:
                print(f"  {key:20s} timed out")
            else:
                print(f"  {key:20s} M {row['mass_matrix']:6.2f} s  g {row['gravity_vector']:6.2f} s  "
                      f"C {row['coriolis_matrix']:6.2f} s  total {row['total']:6.2f} s")
        result["sympy_s"] = st
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
