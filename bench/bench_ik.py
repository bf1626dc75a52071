"""IK benchmark, TRAC-IK's protocol: random reachable configurations -> FK -> IK from the
midpoint of the joint limits, full 6-D pose; success = position error < 1e-5 m and rotation
error < 1e-5 rad (measured here, the same way for every solver), within the joint limits,
within a 5 ms budget per solve (wall time of the call).

    python bench/bench_ik.py                 # 10,000 targets each for Panda and UR5
    python bench/bench_ik.py --n 1000        # fewer
    python bench/bench_ik.py --targets near-limits --near 0.05   # every joint within 5 % of a limit
    pip install -e '.[bench]'                # the peers: ikpy, roboticstoolbox-python

Solvers: symkin's compiled fast path (the C that ``symkin export --functions ik`` writes,
called through ctypes), ``symkin.ik`` with that backend and with the CasADi backend, IPOPT;
and, when installed, Robotics Toolbox ``ik_LM`` (C++) and ``ikine_LM`` (Python), and ikpy.
The slow solvers run on the first ``--n-slow`` targets only. ``--targets`` picks the
configurations the targets come from: ``uniform`` (TRAC-IK's protocol: uniform within the
limits) and/or ``near-limits`` (each joint within ``--near`` of its range, 5 % by default, from
its lower or upper limit, the side drawn at random per joint), the hard case for solvers that
clamp at the limits. Published for comparison
(TRAC-IK paper, same protocol): TRAC-IK 99.88 % / 0.37 ms (Panda), 99.17 % / 0.37 ms (UR5);
KDL 62 % (Panda), 17 % (UR5).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import symkin  # noqa: E402
from symkin.codegen.ik import compiled_ik  # noqa: E402

ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link8"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
}
TOL = 1e-5


def configurations(kind, lo, hi, n, rng, near=0.05):
    """``(n, dof)`` joint vectors: ``uniform`` within the limits, or ``near-limits`` (each joint
    within ``near`` times its range of its lower or upper limit, the side drawn per joint)."""
    if kind == "uniform":
        return rng.uniform(lo, hi, (n, len(lo)))
    if kind != "near-limits":
        raise ValueError(f"unknown --targets {kind!r} (uniform, near-limits)")
    depth = rng.uniform(0.0, near, (n, len(lo))) * (hi - lo)
    upper_side = rng.random((n, len(lo))) < 0.5
    return np.where(upper_side, hi - depth, lo + depth)


def urdf_path(rel):
    from robot_data import robots_dir
    d = robots_dir()
    if d is None:
        sys.exit("example-robot-data is not installed (pip install example-robot-data)")
    return d / rel


def errors(fk, q, T_t):
    T = np.array(fk(q))
    Rd = T[:3, :3].T @ T_t[:3, :3]
    d = np.array([Rd[2, 1] - Rd[1, 2], Rd[0, 2] - Rd[2, 0], Rd[1, 0] - Rd[0, 1]])
    return np.linalg.norm(T[:3, 3] - T_t[:3, 3]), np.arctan2(np.linalg.norm(d) / 2, (np.trace(Rd) - 1) / 2)


class Tally:
    def __init__(self, name):
        self.name, self.times, self.ok, self.late = name, [], [], 0

    def add(self, seconds, verdict):
        self.times.append(seconds)
        self.ok.append(verdict == "ok")
        self.late += verdict == "late"

    def row(self):
        t = np.array(self.times) * 1e3
        return {"solver": self.name, "n": len(t), "success": float(np.mean(self.ok)), "mean_ms": float(t.mean()),
                "median_ms": float(np.median(t)), "p99_ms": float(np.percentile(t, 99)), "late": self.late}


def judge(fk, q, T, lo, hi, seconds, budget):
    """``ok``; ``late`` (accurate, within limits, but over the budget); or ``fail``."""
    if q is None:
        return "fail"
    q = np.asarray(q, dtype=float).reshape(-1)
    if not np.all(np.isfinite(q)) or np.any(q < lo - 1e-12) or np.any(q > hi + 1e-12):
        return "fail"
    pe, re = errors(fk, q, T)
    if not (pe < TOL and re < TOL):
        return "fail"
    return "ok" if seconds <= budget else "late"


# ----------------------------------------------------------------------------
# peers


def pruned_urdf(path, tip):
    """The URDF cut to the chain root -> tip, without meshes (the peers' loaders need no packages)."""
    tree = ET.parse(path)
    root = tree.getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    links, joints, link = set(), set(), tip
    while link in by_child:
        links.add(link)
        j = by_child[link]
        joints.add(j.get("name"))
        link = j.find("parent").get("link")
    links.add(link)
    for el in list(root):
        if el.tag == "link" and el.get("name") in links:
            for tag in ("visual", "collision"):
                for e in el.findall(tag):
                    el.remove(e)
        elif not (el.tag == "joint" and el.get("name") in joints):
            root.remove(el)
    out = Path(tempfile.mkdtemp()) / Path(path).name
    tree.write(out)
    return str(out), link


def peer_solvers(path, tip, robot):
    """name -> solve(T, q0) -> q (or None), for the peers that import."""
    out = {}
    p, base = pruned_urdf(path, tip)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import roboticstoolbox as rtb
            ets = rtb.Robot.URDF(p).ets(end=tip)
        assert ets.n == robot.n

        def rtb_cpp(tol):
            def f(T, q0):
                sol = ets.ik_LM(T, q0=q0, tol=tol, joint_limits=True)
                return sol.q if sol.success else None
            return f

        def rtb_py(T, q0):
            sol = ets.ikine_LM(T, q0=q0, tol=1e-12, joint_limits=True, seed=0)
            return sol.q if sol.success else None
        out["RTB ik_LM (C++), tol 1e-6 (default)"] = (rtb_cpp(1e-6), False)
        out["RTB ik_LM (C++), tol 1e-12"] = (rtb_cpp(1e-12), False)
        out["RTB ikine_LM (Python), tol 1e-12"] = (rtb_py, True)
    except ImportError:
        print("  (roboticstoolbox-python not installed: pip install -e '.[bench]')")
    try:
        import ikpy.chain
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            chain = ikpy.chain.Chain.from_urdf_file(p, base_elements=[base])
            mask = [link.joint_type != "fixed" for link in chain.links]
            chain = ikpy.chain.Chain.from_urdf_file(p, base_elements=[base], active_links_mask=mask)
        mask = np.array(mask)
        assert mask.sum() == robot.n

        def ikpy_solve(T, q0):
            full = np.zeros(len(mask))
            full[mask] = q0
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return chain.inverse_kinematics_frame(T, initial_position=full, orientation_mode="all")[mask]
        out["ikpy 3 (scipy)"] = (ikpy_solve, True)
    except ImportError:
        print("  (ikpy not installed: pip install -e '.[bench]')")
    return out


def export_module(path, tip, name):
    """``symkin export URDF --tip TIP --functions fk,jacobian,ik`` into a temporary folder, imported."""
    import importlib.util
    from symkin import cli
    out = Path(tempfile.mkdtemp()) / name
    code = cli.main(["export", str(path), "--tip", tip, "--out", str(out), "--functions", "fk,jacobian,ik"])
    if code != 0:
        print(f"  (symkin export failed with exit code {code}; skipping the exported module)")
        return None
    spec = importlib.util.spec_from_file_location(f"{name}_exported", out / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------------------


def run_robot(name, n, n_slow, budget, seed, peers, kind="uniform", near=0.05):
    rel, tip = ROBOTS[name]
    path = urdf_path(rel)
    robot = symkin.load(str(path), tip=tip)
    fk = robot.function("fk")
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    mid = (lo + hi) / 2
    rng = np.random.default_rng(seed)
    qs = configurations(kind, lo, hi, n, rng, near)
    targets = [np.array(fk(q)) for q in qs]
    rows = []

    solver = compiled_ik(robot)
    solver(targets[0], mid, lo, hi, 1e-5, 100, 1, 0.0, 0)        # warm up
    t = time.perf_counter()
    for _ in range(2000):
        solver(targets[0], qs[0], lo, hi, 1e-5, 100, 1, 0.0, 0)   # converged at once: the call overhead
    call_us = (time.perf_counter() - t) / 2000 * 1e6

    tally, its = Tally("symkin C fast path (ctypes)"), []
    for k, T in enumerate(targets):
        t = time.perf_counter()
        status, q, err, it, _ = solver(T, mid, lo, hi, TOL, 100, 1 << 30, budget, k)
        dt = time.perf_counter() - t
        tally.add(dt, judge(fk, q, T, lo, hi, dt, budget) if status == 0 else "fail")
        its.append(it)
    rows.append(tally.row())
    # the cost of one iteration: time beyond the call overhead, per iteration
    step_us = max(sum(tally.times) * 1e6 - len(its) * call_us, 0.0) / max(sum(its), 1)

    exported = export_module(path, tip, robot.name)
    if exported is not None:
        tally = Tally("exported NAME.ik (generated module, C)")
        exported.ik(targets[0])
        for k, T in enumerate(targets):
            t = time.perf_counter()
            q, ok, _ = exported.ik(T, max_attempts=1 << 30, time_budget=budget, seed=k)
            dt = time.perf_counter() - t
            tally.add(dt, judge(fk, q, T, lo, hi, dt, budget) if ok else "fail")
        rows.append(tally.row())

    configs = [("symkin.ik default (lm in C, then ipopt)", dict(), n),
               ("symkin.ik lm, backend casadi", dict(method="lm", backend="casadi"), n_slow),
               ("symkin.ik auto, backend casadi", dict(method="auto", backend="casadi"), n_slow),
               ("symkin.ik ipopt", dict(method="ipopt"), min(n_slow, 300))]
    for label, opts, count in configs:
        if count == 0:
            continue                            # --n-slow 0: the slow configurations are skipped
        tally = Tally(label)
        symkin.ik(robot, targets[0], **opts)   # build / compile outside the timing
        for k, T in enumerate(targets[:count]):
            t = time.perf_counter()
            res = symkin.ik(robot, T, time_budget=budget, seed=k, **opts)
            dt = time.perf_counter() - t
            tally.add(dt, judge(fk, res.q, T, lo, hi, dt, budget) if res.success else "fail")
        rows.append(tally.row())

    if peers:
        for label, (f, slow) in peer_solvers(path, tip, robot).items():
            if slow and n_slow == 0:
                continue
            tally = Tally(label)
            f(targets[0], mid)
            for T in targets[:(n_slow if slow else n)]:
                t = time.perf_counter()
                try:
                    q = f(T, mid)
                except Exception:   # a peer's failure is a failed solve, not a crash of the bench
                    q = None
                dt = time.perf_counter() - t
                tally.add(dt, judge(fk, q, T, lo, hi, dt, budget))
            rows.append(tally.row())
    return {"robot": name, "dof": robot.n, "targets": n, "kind": kind, "step_us": step_us, "call_overhead_us": call_us,
            "iterations_mean": float(np.mean(its)), "iterations_median": float(np.median(its)), "rows": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=10000, help="targets per robot (default 10000)")
    ap.add_argument("--n-slow", type=int, default=1000, help="targets for the slow solvers (default 1000)")
    ap.add_argument("--budget", type=float, default=0.005, help="seconds per solve (default 0.005)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--robots", default="panda,ur5")
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument("--targets", default="uniform,near-limits",
                    help="uniform and/or near-limits (comma-separated; default both)")
    ap.add_argument("--near", type=float, default=0.05,
                    help="near-limits: each joint within this fraction of its range of a limit (default 0.05)")
    ap.add_argument("--json", help="also write the results to this file")
    args = ap.parse_args(argv)
    results = []
    for name, kind in ((r, k) for r in args.robots.split(",") for k in args.targets.split(",")):
        what = "uniform" if kind == "uniform" else f"near the limits (within {args.near * 100:g} %)"
        print(f"{name}, targets {what}: {args.n} targets (slow solvers: {min(args.n, args.n_slow)}), budget "
              f"{args.budget * 1e3:g} ms, success = 1e-5 m / 1e-5 rad within limits", flush=True)
        r = run_robot(name, args.n, min(args.n, args.n_slow), args.budget, args.seed, not args.no_peers, kind,
                      args.near)
        results.append(r)
        print(f"  compiled fast path: {r['step_us']:.2f} us per DLS iteration, {r['call_overhead_us']:.1f} us "
              f"per call (ctypes, incl. one iteration), iterations per solve mean {r['iterations_mean']:.1f} / "
              f"median {r['iterations_median']:.0f}")
        print(f"  {'solver':44s} {'n':>6s} {'success':>9s} {'mean ms':>9s} {'median ms':>10s} {'p99 ms':>8s} "
              f"{'late':>5s}")
        for row in r["rows"]:
            print(f"  {row['solver']:44s} {row['n']:6d} {row['success'] * 100:8.2f}% {row['mean_ms']:9.3f} "
                  f"{row['median_ms']:10.3f} {row['p99_ms']:8.3f} {row['late']:5d}", flush=True)
        print("  (late: accurate and within limits, but over the budget -- counted as failures)")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    sys.exit(main())
