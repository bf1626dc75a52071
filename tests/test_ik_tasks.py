"""IK where it is hardest: task masks, targets an arm cannot match in full, targets near the joint
limits, continuous joints.

Independent checks: the planar arms' textbook closed forms (tool at ``a1 c1 + a2 c12``, orientation
``phi = q1 + q2 + q3``), the forward kinematics of the answer, and the component definitions of
docs/ik.md (rotation about the world axes: ``R_target = exp([w]) R``).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import symkin
from symkin import lie
from symkin.cli import main
from symkin.engines import NUMPY
from symkin.inverse_kinematics.task import full_pose_check, parse_mask
from helpers import WHEEL3  # noqa: E402

TOL = 1e-5


def pose(x, y, z, roll=0.0, pitch=0.0, yaw=0.0):
    return np.asarray(lie.xyz_rpy(np.array([x, y, z]), [roll, pitch, yaw], NUMPY), dtype=float)


def world_rotation_error(robot, q, T):
    """``w`` with ``R_target = exp([w]) R(q)`` (NumPy, from the answer's forward kinematics)."""
    R = np.array(robot.function("fk")(q), dtype=float)[:3, :3]
    return np.asarray(lie.log_so3(T[:3, :3] @ R.T, NUMPY), dtype=float).reshape(-1)


@pytest.fixture(scope="module")
def planar2r():
    return symkin.load("planar2r")


@pytest.fixture(scope="module")
def planar3r():
    return symkin.load("planar3r")


def test_parse_mask_names_aliases_flags_and_errors():
    assert parse_mask("x,y,yaw") == (True, True, False, False, False, True)
    assert parse_mask(["X", "roll"]) == (True, False, False, True, False, False)
    assert parse_mask([1, 1, 1, 0, 0, 0]) == (True, True, True, False, False, False)
    assert parse_mask(None) is None
    with pytest.raises(ValueError, match="unknown task component 'q'"):
        parse_mask("x,q")
    with pytest.raises(ValueError, match="at least one"):
        parse_mask("")


def test_planar2r_full_pose_fails_fast_with_a_hint(planar2r, capsys):
    """Before: 200 ms and 27,045 restarts, then `success: false` and no word why."""
    code = main(["ik", "planar2r", "--pose", "1.2,0.7,0,0,0,0", "--json"])
    out = capsys.readouterr().out
    import json
    d = json.loads(out)
    assert code == 1 and d["success"] is False
    assert "2 joints" in d["hint"] and "x, y, rz" in d["hint"] and "--mask x,y" in d["hint"]
    res = symkin.ik(planar2r, pose(1.2, 0.7, 0))
    assert not res.success and res.attempts <= 20 and res.iterations <= 20 * 100
    # a full pose the arm does reach (made from a joint vector) is still solved
    T = np.array(planar2r.function("fk")([0.4, 1.1]))
    res = symkin.ik(planar2r, T)
    assert res.success and not res.hint


def test_a_component_the_arm_cannot_change_is_named(planar2r, planar3r):
    reach = full_pose_check(planar2r, pose(1.2, 0.7, 0.5), TOL)       # the arm moves in the plane z = 0
    assert reach.out_of_reach and reach.mismatched == ("z",)
    res = symkin.ik(planar3r, pose(1.2, 0.7, 0, roll=0.2, yaw=0.3))
    assert not res.success and "rx, ry" in res.hint and "--mask x,y,rz" in res.hint
    assert full_pose_check(symkin.load("ur5"), pose(0.3, 0.2, 0.4), TOL) is None     # 6 DoF: no restriction


@pytest.mark.parametrize("method", ["auto", "lm", "ipopt", "pinv", "dls", "newton", "transpose", "analytic"])
def test_mask_x_y_on_planar2r_every_method(planar2r, method):
    a1, a2 = 1.0, 0.8
    T = pose(1.2, 0.7, 0.0, yaw=2.0)            # the yaw is not asked for
    res = symkin.ik(planar2r, T, q0=[0.3, 0.5], mask="x,y", method=method, seed=3, time_budget=2.0)
    assert res.success, (method, res)
    q1, q2 = res.q
    x, y = a1 * math.cos(q1) + a2 * math.cos(q1 + q2), a1 * math.sin(q1) + a2 * math.sin(q1 + q2)
    assert math.hypot(x - 1.2, y - 0.7) < TOL
    assert res.position_error < TOL and res.rotation_error == 0.0


@pytest.mark.parametrize("method", ["auto", "ipopt", "pinv", "newton", "analytic"])
def test_mask_x_y_yaw_on_planar3r_meets_the_yaw(planar3r, method):
    """z is free: a target off the arm's plane is met in x, y and yaw = q1 + q2 + q3. A tilted
    target: rz is the world-z component of the rotation error w (R_target = exp([w]) R), as
    documented (the Robotics Toolbox's ikine mask weighs the same components)."""
    T = pose(1.2, 0.7, 0.3, yaw=0.3)
    res = symkin.ik(planar3r, T, q0=[0.3, 0.5, -0.4], mask=("x", "y", "yaw"), method=method, seed=1, time_budget=2.0)
    assert res.success, (method, res)
    assert abs(math.remainder(sum(res.q) - 0.3, 2 * math.pi)) < TOL
    Tq = np.array(planar3r.function("fk")(res.q))
    assert np.linalg.norm(Tq[:2, 3] - T[:2, 3]) < TOL
    T = pose(1.2, 0.7, 0.0, roll=0.2, pitch=-0.1, yaw=0.3)
    res = symkin.ik(planar3r, T, q0=[0.3, 0.5, -0.4], mask="x,y,rz", method=method, seed=1, time_budget=2.0)
    assert res.success, (method, res)
    assert abs(world_rotation_error(planar3r, res.q, T)[2]) < TOL


def test_mask_on_a_six_dof_arm_leaves_the_other_components_free():
    ur5 = symkin.load("ur5")
    q_true = np.array([0.3, -1.1, 1.2, 0.4, -0.5, 0.6])
    T = np.array(ur5.function("fk")(q_true))
    T[:3, :3] = lie.Rx(0.3, NUMPY) @ T[:3, :3]          # tilt the target about world x: rx is then unmet
    for method in ("auto", "ipopt", "dls"):
        res = symkin.ik(ur5, T, q0=q_true, mask="x,y,z,ry,rz", method=method, time_budget=2.0)
        assert res.success, method
        Tq = np.array(ur5.function("fk")(res.q))
        assert np.linalg.norm(Tq[:3, 3] - T[:3, 3]) < TOL
        w = world_rotation_error(ur5, res.q, T)
        assert np.all(np.abs(w[1:]) < 2 * TOL) and abs(w[0]) > 0.01, (method, w)
    position = symkin.ik(ur5, T, q0=q_true, mask="x,y,z")
    assert position.success and position.rotation_error == 0.0


@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_mask_with_either_backend_of_the_fast_path(planar2r, backend):
    res = symkin.ik(planar2r, pose(1.2, 0.7, 0.0, yaw=2.0), q0=[0.3, 0.5], mask="x,y", method="lm", backend=backend)
    assert res.success and res.position_error < TOL and res.rotation_error == 0.0
    Tq = np.array(planar2r.function("fk")(res.q))
    assert np.linalg.norm(Tq[:2, 3] - [1.2, 0.7]) < TOL


def test_analytic_refuses_a_mask_its_closed_form_cannot_solve():
    with pytest.raises(ValueError, match="analytic.*mask 'x,y'"):
        symkin.ik(symkin.load("ur5"), pose(0.3, 0.2, 0.4), mask="x,y", method="analytic")


@pytest.mark.parametrize("argv, message", [
    (["--mask", "x,foo"], "unknown task component 'foo'"),
    (["--mask", "x,y", "--position-only"], "either position_only or mask"),
    (["--position-only", "--backend", "c"], "backend 'c' solves the full pose or a mask"),
    (["--mask", "x,y", "--all"], "--mask does not go with --all"),
])
def test_mask_errors_on_the_command_line(argv, message, capsys):
    code = main(["ik", "planar2r", "--pose", "1.2,0.7,0,0,0,0", *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_continuous_joints_come_back_wrapped(tmp_path):
    """A revolute joint without limits: its IK result is in (-pi, pi]. Before: 4.0 stayed 4.0."""
    spec = tmp_path / "wheel3.yaml"
    spec.write_text(WHEEL3)
    robot = symkin.load(str(spec))
    q_true = np.array([4.0, 0.4, -4.5])
    T = np.array(robot.function("fk")(q_true))
    for method in ("lm", "ipopt", "dls"):
        res = symkin.ik(robot, T, q0=q_true + 0.05, method=method, time_budget=2.0)
        assert res.success, method
        assert np.all(res.q[[0, 2]] > -math.pi) and np.all(res.q[[0, 2]] <= math.pi), (method, res.q)
        np.testing.assert_allclose(np.array(robot.function("fk")(res.q)), T, atol=TOL)
        assert res.q[1] == pytest.approx(0.4, abs=1e-3) or abs(res.q[1]) <= 2      # limited joint untouched


def near_limit_configurations(lo, hi, count, seed, near=0.05):
    """Every joint within ``near`` of its range of its lower or upper limit (the side drawn per joint)."""
    rng = np.random.default_rng(seed)
    depth = rng.uniform(0.0, near, (count, len(lo))) * (hi - lo)
    return np.where(rng.random((count, len(lo))) < 0.5, hi - depth, lo + depth)


def test_targets_near_the_joint_limits_are_solved_as_reliably_as_in_the_middle():
    """Panda, every joint within 5 % of a limit, at most 100 attempts from the midpoint (a count,
    not a time: deterministic). Before: 189 of these 200 solved (clamped steps stall at the limits);
    after: 199 (bench/bench_ik.py --targets near-limits: 98.1 % -> 100 % of 10,000 within 5 ms)."""
    panda = symkin.load("panda")
    lo, hi = np.array(panda.lower), np.array(panda.upper)
    fk = panda.function("fk")
    solved = 0
    for k, q in enumerate(near_limit_configurations(lo, hi, 200, seed=11)):
        T = np.array(fk(q))
        res = symkin.ik(panda, T, method="lm", backend="c", max_attempts=100, time_budget=10.0, seed=k)
        if res.success:
            assert np.all(res.q >= lo) and np.all(res.q <= hi)
            Tq = np.array(fk(res.q))
            assert np.linalg.norm(Tq[:3, 3] - T[:3, 3]) < TOL
            solved += 1
    assert solved >= 198, solved


needs_cc = pytest.mark.skipif(__import__("symkin.toolchain", fromlist=["x"]).find_compiler() is None,
                              reason="no C compiler")


@needs_cc
def test_exported_ik_takes_a_mask_and_wraps_continuous_joints(tmp_path, monkeypatch):
    """The generated module's ik (the C's NAME_ik_masked, and its NumPy fallback): a mask, and
    continuous joints in (-pi, pi]."""
    import importlib.util
    spec = tmp_path / "wheel3.yaml"
    spec.write_text(WHEEL3)
    out = tmp_path / "out"
    assert main(["export", str(spec), "--out", str(out), "--functions", "fk,jacobian,ik", "--target", "python"]) == 0
    robot = symkin.load(str(spec))
    q_true = np.array([4.0, 0.4, -4.5])
    T = np.array(robot.function("fk")(q_true))
    for fallback in (False, True):
        mod_spec = importlib.util.spec_from_file_location(f"wheel3_tasks_{fallback}", out / "wheel3.py")
        mod = importlib.util.module_from_spec(mod_spec)
        mod_spec.loader.exec_module(mod)
        if fallback:
            monkeypatch.setattr(mod, "_ik_load", lambda: None)
        q, ok, err = mod.ik(T, q0=q_true + 0.05)
        assert ok and np.all(q[[0, 2]] > -math.pi) and np.all(q[[0, 2]] <= math.pi), (fallback, q)
        np.testing.assert_allclose(np.array(robot.function("fk")(q)), T, atol=1e-6)
        q, ok, err = mod.ik(T, q0=q_true + 0.05, mask="x,y,z", time_budget=0.5)
        assert ok and err[1] == 0.0 and np.linalg.norm(np.array(robot.function("fk")(q))[:3, 3] - T[:3, 3]) < TOL
        with pytest.raises(ValueError, match="unknown task component"):
            mod.ik(T, mask="x,w")
