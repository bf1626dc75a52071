"""Trajectory optimisation (symkin.optimal_control.plan, ``symkin plan``).

Checked independently of the transcription: every sample within the joint, velocity and effort limits;
``tau = M qdd + C qd + g + friction`` at every sample (symkin's ``tau``, 1e-6); and a forward integration
written here -- classical RK4 of symkin's ``qdd``, one step per sample interval, the planned torque held
on it, from the planned start -- stays within 1e-3 rad of the planned samples. Start and goal are seeded
random configurations inside the limits.
"""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import symkin
from symkin.cli import main
from symkin.errors import InputError
from symkin.optimal_control import plan

SEED = 2024


@pytest.fixture(scope="module")
def panda():
    return symkin.load("panda")


def limits(robot):
    vel = np.array([j.velocity_limit for j in robot.coordinates], dtype=float)
    eff = np.array([j.effort_limit for j in robot.coordinates], dtype=float)
    return np.array(robot.lower), np.array(robot.upper), vel, eff


def seeded_states(robot, seed=SEED, share=0.25):
    lo, hi, _, _ = limits(robot)
    rng = np.random.default_rng(seed)
    mid, span = (lo + hi) / 2, hi - lo
    return mid + rng.uniform(-share, share, robot.n) * span, mid + rng.uniform(-share, share, robot.n) * span


def rk4_replay(robot, traj):
    """The states of RK4 (one step per interval, torque held) from the plan's first sample."""
    qdd = robot.numeric("qdd")
    n = robot.n
    x = np.concatenate([traj.q[0], traj.qd[0]])
    out = [x]
    for k in range(traj.intervals):
        h = traj.t[k + 1] - traj.t[k]

        def f(z, u=traj.tau[k]):
            return np.concatenate([z[n:], qdd(z[:n], z[n:], u)])
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


def assert_feasible_and_consistent(robot, traj):
    lo, hi, vel, eff = limits(robot)
    assert traj.success, traj.status
    assert np.all(traj.q >= lo) and np.all(traj.q <= hi)
    assert np.all(np.abs(traj.qd) <= vel)
    assert np.all(np.abs(traj.tau) <= eff)
    tau = robot.numeric("tau")
    for k in range(len(traj.t)):
        assert np.abs(tau(traj.q[k], traj.qd[k], traj.qdd[k]) - traj.tau[k]).max() < 1e-6
    replay = rk4_replay(robot, traj)
    assert np.abs(replay[:, :robot.n] - traj.q).max() < 1e-3


def test_minimum_torque_plan_on_the_panda(panda):
    q0, q1 = seeded_states(panda)
    traj = plan(panda, q0, q1, duration=2.0, intervals=50)
    assert_feasible_and_consistent(panda, traj)
    assert traj.t.shape == (51,) and traj.q.shape == traj.qd.shape == traj.tau.shape == (51, 7)
    np.testing.assert_allclose(traj.q[0], q0, atol=1e-12)
    np.testing.assert_allclose(traj.q[-1], q1, atol=1e-9)
    assert np.abs(traj.qd[[0, -1]]).max() < 1e-9
    assert traj.duration == pytest.approx(2.0) and traj.objective == "torque"
    # the optimum beats the quintic guess's torques
    from symkin.optimal_control import quintic
    qg, qdg, qddg = quintic(q0, np.zeros(7), q1, np.zeros(7), 2.0, traj.t[:-1])
    guess = np.array([panda.numeric("tau")(qg[k], qdg[k], qddg[k]) for k in range(50)])
    assert np.sum(traj.tau[:-1] ** 2) < np.sum(guess ** 2)


def test_plan_to_a_goal_pose(panda):
    q0, q1 = seeded_states(panda, seed=SEED + 1)
    T = np.asarray(panda.function("fk")(q1))
    traj = plan(panda, q0, pose=T, duration=2.0, intervals=20)
    assert_feasible_and_consistent(panda, traj)
    assert np.abs(np.asarray(panda.function("fk")(traj.q[-1])) - T).max() < 1e-6


def test_minimum_time_plan_reaches_a_torque_or_velocity_limit():
    ur5 = symkin.load("ur5")
    q0, q1 = seeded_states(ur5, share=0.1)
    traj = plan(ur5, q0, q1, min_time=True, intervals=15)
    assert_feasible_and_consistent(ur5, traj)
    lo, hi, vel, eff = limits(ur5)
    slower = plan(ur5, q0, q1, duration=traj.duration * 0.9, intervals=15, max_iterations=300)
    assert not slower.success                        # nothing shorter is feasible on this grid
    assert max(np.max(np.abs(traj.tau) / eff), np.max(np.abs(traj.qd) / vel)) > 0.99


def test_the_casadi_backend_gives_the_same_plan():
    robot = symkin.load("planar2r")
    a = plan(robot, [0.0, 0.0], [1.0, -0.5], duration=1.0, intervals=10, backend="casadi")
    b = plan(robot, [0.0, 0.0], [1.0, -0.5], duration=1.0, intervals=10, backend="c")
    assert a.success and b.success and a.backend == "casadi" and b.backend == "c"
    np.testing.assert_allclose(a.tau, b.tau, atol=1e-6)


def test_bad_input_raises(panda):
    q0, q1 = seeded_states(panda)
    with pytest.raises(InputError, match="outside its limits"):
        plan(panda, q0, q1 + 10)
    with pytest.raises(InputError, match="finite"):
        plan(panda, q0 * np.nan, q1)
    with pytest.raises(InputError, match="7 joints"):
        plan(panda, q0[:3], q1)
    with pytest.raises(InputError, match="positive"):
        plan(panda, q0, q1, duration=-1)


def test_cli_plan_writes_csv_and_json(panda, tmp_path, capsys):
    q0, q1 = seeded_states(panda, seed=SEED + 2)
    out = tmp_path / "traj.csv"
    argv = ["plan", "panda", "--from", ",".join(repr(float(x)) for x in q0), "--to", ",".join(repr(float(x)) for x in q1),
            "--duration", "1.5", "--intervals", "20", "--out", str(out), "--plot", str(tmp_path / "traj.png"), "--json", "--verbose"]
    assert main(argv) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["success"] is True and d["status"] == "Solve_Succeeded" and d["intervals"] == 20
    assert "plan: IPOPT iteration" in cap.err and "plan: solved" in cap.err     # --verbose: every iteration
    assert f"wrote {out} (the trajectory)" in cap.err and "traj.png (the plot)" in cap.err
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t"] + [f"q_{i}" for i in range(1, 8)] + [f"qd_{i}" for i in range(1, 8)] + \
        [f"tau_{i}" for i in range(1, 8)]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (21, 22)
    np.testing.assert_array_equal(data[:, 0], d["t"])
    np.testing.assert_array_equal(data[:, 15:], d["tau"])
    assert (tmp_path / "traj.png").stat().st_size > 10000


@pytest.mark.parametrize("extra, message", [
    (["--to", "0,0,0,-1.5,0,1.5,5"], "outside its limits"),
    (["--to", "0,0,0,-1.5,0,nan,0"], "not a finite number"),
    (["--to", "0,0,0"], "7 joints"),
    (["--to", "0,0,x,-1.5,0,1.5,0"], "--to: 'x' is not a number"),
    (["--to", "0,0,0,-1.5,0,1.5,0", "--intervals", "0"], "intervals"),
    (["--to", "0,0,0,-1.5,0,1.5,0", "--duration", "0"], "duration"),
    (["--to", "0,0,0,-1.5,0,1.5,0", "--from-qd", "0,0,0,0,0,0,9"], "velocity limits"),
    ([], "give the goal"),
])
def test_cli_bad_input_is_one_error_line_exit_2(extra, message, capsys):
    assert main(["plan", "panda", "--from", "0.1,0,0,-1.5,0,1.5,0", "--quiet", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and message in err[0]


def test_cli_infeasible_duration_exits_1_with_the_solver_status(tmp_path, capsys):
    out = tmp_path / "traj.csv"
    assert main(["plan", "panda", "--from", "0,0,0,-1.5,0,1.5,0", "--to", "2,1,1,-0.5,1,2.5,1", "--duration", "0.1",
                 "--intervals", "10", "--out", str(out), "--json"]) == 1
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["success"] is False and d["status"] in ("Infeasible_Problem_Detected", "Restoration_Failed",
                                                     "Local_Infeasibility", "Maximum_Iterations_Exceeded")
    assert d["status"] in cap.err and not out.exists()          # the summary line names it (not with --quiet)


def test_cli_unreachable_pose_exits_1(capsys):
    assert main(["plan", "panda", "--from", "0,0,0,-1.5,0,1.5,0", "--pose", "3,0,0,0,0,0", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "error: --pose" in err and "not reachable" in err


def test_the_externals_flags_keep_the_numbers(tmp_path, monkeypatch):
    """With GCC the planner's externals (``toolchain.compiled_functions``) add the register allocator's
    simpler algorithm for huge functions (``--param ira-max-conflict-table-size=1``); it decides where
    values live, not how they are computed: a function compiled with and without it gives the same
    bits, and the same as CasADi's virtual machine here (seeded inputs)."""
    import casadi as ca

    from symkin import toolchain
    cc = toolchain.find_compiler()
    if cc is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("SYMKIN_CACHE", str(tmp_path))
    flags = toolchain.external_flag_list(cc)
    assert flags[:len(toolchain.EXTERNAL_CFLAGS)] == toolchain.EXTERNAL_CFLAGS
    assert ("--param" in flags) == bool(toolchain._IS_GCC.get(cc))
    x = ca.SX.sym("x", 3)
    f = ca.Function("ext_f", [x], [ca.vertcat(ca.sin(x[0]) * x[1] / (1 + x[2] ** 2), ca.atan2(x[2], x[0]) - x[1] * x[1])])
    with_param = toolchain.compiled_functions([f], "ext_with")[0]
    monkeypatch.setattr(toolchain, "GCC_EXTERNAL_CFLAGS", [])
    without = toolchain.compiled_functions([f], "ext_without")[0]
    for v in np.random.default_rng(SEED).uniform(-2, 2, (20, 3)):
        a, b, c = (np.array(g(v)).ravel() for g in (with_param, without, f))
        assert a.tobytes() == b.tobytes() == c.tobytes()
