"""Kinematics speed: symkin's CasADi FK/Jacobian vs Pinocchio from Python, in one run.

    python bench/bench_kinematics.py [--n 20000]

Prints per-call times (µs) and ratios, the end-to-end time of ``symkin eval panda fk``,
and the import time of ``symkin``. Numbers depend on the machine; compare ratios.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def per_call(fn, n):
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n * 1e6


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=20000)
    args = ap.parse_args()
    import pinocchio as pin
    import symkin
    from robot_data import urdf

    path = str(urdf("panda_description/urdf/panda.urdf"))
    t = time.perf_counter()
    robot = symkin.load(path, tip="panda_link8")
    fk, J = robot.function("fk"), robot.function("jacobian", frame="body")
    fk_n, J_n = robot.numeric("fk"), robot.numeric("jacobian", frame="body")
    build = time.perf_counter() - t
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    fid = model.getFrameId("panda_link8")
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, robot.n)
    qp = pin.neutral(model)
    qp[: robot.n] = q
    # numpy in, numpy out, as a user calls them
    t_fk = per_call(lambda: np.asarray(fk(q)), args.n)
    t_J = per_call(lambda: np.asarray(J(q)), args.n)
    t_fkn = per_call(lambda: fk_n(q), args.n)
    t_Jn = per_call(lambda: J_n(q), args.n)
    t_pfk = per_call(lambda: (pin.framesForwardKinematics(model, data, qp), data.oMf[fid].homogeneous), args.n)
    t_pJ = per_call(lambda: pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL), args.n)
    print(f"panda (URDF to panda_link8): symkin load + build fk, J_body: {build * 1e3:.0f} ms")
    print(f"{'':28}{'Function(DM)':>14}{'robot.numeric':>15}{'Pinocchio':>12}{'ratio numeric/pin':>19}")
    print(f"{'fk (framesForwardKin.)':28}{t_fk:11.2f} µs{t_fkn:12.2f} µs{t_pfk:9.2f} µs{t_fkn / t_pfk:19.2f}")
    print(f"{'J  (computeFrameJacobian)':28}{t_J:11.2f} µs{t_Jn:12.2f} µs{t_pJ:9.2f} µs{t_Jn / t_pJ:19.2f}")
    print(f"SX instructions: fk {fk.n_instructions()}, J_body {J.n_instructions()}")

    name = "panda" if "panda" in symkin.builtin_names() else path
    cmd = [sys.executable, "-m", "symkin", "eval", name, "fk", "--q", ",".join(["0.1"] * 7), "--json"]
    if name == path:
        cmd += ["--tip", "panda_link8"]
    runs = []
    for _ in range(3):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        runs.append(time.perf_counter() - t)
    print(f"`symkin eval {Path(name).name} fk --json` end to end: best of 3 {min(runs) * 1e3:.0f} ms")
    runs = []
    for _ in range(3):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import symkin"], check=True)
        runs.append(time.perf_counter() - t)
    base = min(subprocess_time([sys.executable, "-c", "pass"]) for _ in range(3))
    print(f"`import symkin`: {(min(runs) - base) * 1e3:.0f} ms (interpreter start {base * 1e3:.0f} ms subtracted)")


def subprocess_time(cmd):
    t = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
