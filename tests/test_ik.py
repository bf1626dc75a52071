"""Inverse kinematics: symkin.ik on Panda and UR5 (errors measured by Pinocchio), the methods,
the documented outcomes for unreachable / singular / NaN targets, and ``symkin ik``.

Tolerances: success is 1e-5 m and 1e-5 rad (the library default, TRAC-IK's protocol); the
independent re-measurement by Pinocchio agrees with ours to ~1e-15, so the same 1e-5 bound
is asserted on Pinocchio's numbers.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

import symkin
from symkin import cli, lie
from symkin.engines import NUMPY

from robot_data import urdf

pin = pytest.importorskip("pinocchio")

ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link8"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
}
TOL = 1e-5


class PinFK:
    """Pinocchio's pose of the tip frame, as a function of symkin's joint vector."""

    def __init__(self, path, tip, robot):
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(tip)
        self.idx = [self.model.joints[self.model.getJointId(name)].idx_q for name in robot.joint_names]

    def __call__(self, q):
        qf = pin.neutral(self.model)
        qf[self.idx] = q
        pin.framesForwardKinematics(self.model, self.data, qf)
        return self.data.oMf[self.frame].homogeneous


def pose_errors(T, T_t):
    Rd = T[:3, :3].T @ T_t[:3, :3]
    ang = np.arccos(np.clip((np.trace(Rd) - 1) / 2, -1, 1))
    w = lie.log_so3(Rd, NUMPY)     # accurate for small angles, where arccos is not
    return float(np.linalg.norm(T[:3, 3] - T_t[:3, 3])), float(min(ang, np.linalg.norm(w)) if ang < 1e-3 else ang)


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request):
    rel, tip = ARMS[request.param]
    path = urdf(rel)
    robot = symkin.load(str(path), tip=tip)
    return robot, PinFK(path, tip, robot)


def random_targets(robot, count, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    fk = robot.function("fk")
    qs = rng.uniform(lo, hi, (count, robot.n))
    return qs, [np.array(fk(q)) for q in qs]


def check_batch(robot, pfk, qs, targets, **options):
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    ok = 0
    for q_true, T in zip(qs, targets):
        assert np.allclose(pfk(q_true), T, atol=1e-9)       # the two FKs agree on the target
        res = symkin.ik(robot, T, **options)
        assert np.all(res.q >= lo) and np.all(res.q <= hi)
        pe, re = pose_errors(pfk(res.q), T)
        if res.success:
            assert pe < TOL and re < TOL, (pe, re)
            assert abs(pe - res.position_error) < 1e-12
            ok += 1
    return ok / len(qs)


def test_random_targets_from_midpoint(arm):
    """200 random configurations within limits -> FK -> IK from the midpoint: >= 99 % solved
    (the default method, with the fast path evaluated by CasADi: no compiler involved)."""
    robot, pfk = arm
    qs, targets = random_targets(robot, 200, seed=1)
    # restarts bounded by their count, not by the clock: the same attempts on a loaded machine
    rate = check_batch(robot, pfk, qs, targets, backend="casadi", max_attempts=100, time_budget=600.0)
    assert rate >= 0.99


def test_random_targets_compiled_backend(arm):
    """The same with the fast path compiled to C (the code `symkin export --functions ik` writes)."""
    robot, pfk = arm
    from symkin.toolchain import find_compiler as compiler
    if compiler() is None:
        pytest.skip("no C compiler")
    qs, targets = random_targets(robot, 200, seed=2)
    rate = check_batch(robot, pfk, qs, targets, backend="c", method="lm", max_attempts=100, time_budget=600.0)
    assert rate >= 0.99


def test_auto_backend_falls_back_to_casadi_without_a_compiler(monkeypatch):
    from symkin import toolchain
    monkeypatch.setattr(toolchain, "find_compiler", lambda: None)
    robot = symkin.load("ur5")        # a fresh robot: nothing cached
    T = np.array(robot.function("fk")([0.1, -1.2, 1.0, 0.3, 0.8, -0.4]))
    res = symkin.ik(robot, T)
    assert res.success and ("ik", "compiled") not in robot.memo
    with pytest.raises(RuntimeError, match="compiler"):
        symkin.ik(robot, T, backend="c")


def test_ipopt_solves_and_prefers_the_nearest_solution(arm):
    robot, pfk = arm
    rng = np.random.default_rng(3)
    qs, targets = random_targets(robot, 8, seed=3)
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    for q_true, T in zip(qs, targets):
        q0 = np.clip(q_true + rng.normal(0, 0.05, robot.n), lo, hi)
        res = symkin.ik(robot, T, q0=q0, method="ipopt", time_budget=2.0)
        assert res.success
        pe, re = pose_errors(pfk(res.q), T)
        assert pe < TOL and re < TOL
        # regularised toward q0: never further from the seed than the known solution (plus slack
        # for the ~1e-6-weighted pull being a first-order effect)
        assert np.linalg.norm(res.q - q0) <= np.linalg.norm(q_true - q0) + 1e-3


@pytest.fixture(scope="module")
def ur5():
    return symkin.load("ur5")


@pytest.fixture(scope="module")
def panda():
    return symkin.load("panda")


@pytest.mark.parametrize("method", ["newton", "pinv", "dls"])
def test_textbook_methods_from_a_nearby_seed(ur5, method):
    """Newton-Raphson (inverse, pseudo-inverse) and DLS converge from a seed 0.1 rad away."""
    rng = np.random.default_rng(4)
    fk = ur5.function("fk")
    for _ in range(5):
        q = rng.uniform(-2, 2, 6)
        q[4] = np.sign(q[4]) * max(abs(q[4]), 0.5)          # away from the wrist singularity
        T = np.array(fk(q))
        res = symkin.ik(ur5, T, q0=q + rng.normal(0, 0.1, 6), method=method, max_attempts=1)
        assert res.success, res
        assert res.method == method
        assert np.allclose(np.array(fk(res.q)), T, atol=2e-5)


def test_jacobian_transpose_converges_position_only():
    robot = symkin.load("planar3r")
    fk = robot.function("fk")
    T = np.array(fk([0.4, 0.7, -0.5]))
    res = symkin.ik(robot, T, q0=[0.2, 0.9, -0.3], method="transpose", position_only=True, max_attempts=1,
                    time_budget=60.0)          # one attempt, however slow the machine: no time dependence
    assert res.success and res.position_error < TOL
    assert np.allclose(np.array(fk(res.q))[:2, 3], T[:2, 3], atol=TOL)


def test_newton_needs_a_square_jacobian(panda):
    T = np.array(panda.function("fk")(np.zeros(7)))
    with pytest.raises(ValueError, match="square"):
        symkin.ik(panda, T, method="newton")


def test_position_only(panda):
    """Position only: the tool origin reaches the point; the orientation is whatever it is."""
    T = np.eye(4)
    T[:3, 3] = [0.4, -0.2, 0.5]
    for method in ("auto", "ipopt"):
        res = symkin.ik(panda, T, position_only=True, method=method)
        assert res.success and res.position_error < TOL
        assert np.linalg.norm(np.array(panda.function("fk")(res.q))[:3, 3] - T[:3, 3]) < TOL


def test_unreachable_target_returns_the_best_q(ur5):
    """3 m away (UR5 reaches ~0.85 m): success false, q within limits, and q is the arm pointing at it."""
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.2]
    res = symkin.ik(ur5, T, max_attempts=5, time_budget=600.0)    # restarts bounded by count, not the clock
    assert not res.success
    lo, hi = np.array(ur5.lower), np.array(ur5.upper)
    assert np.all(res.q >= lo) and np.all(res.q <= hi)
    assert np.isfinite(res.position_error) and 2.0 < res.position_error < 2.4    # 3 m minus the reach
    assert res.attempts > 1


def test_target_at_a_singular_configuration(ur5):
    """Elbow stretched (q3 = 0) and wrist singular (q5 = 0): damping still reaches the target;
    Newton with the inverse Jacobian from that singular seed stops the attempt (no exception)."""
    fk = ur5.function("fk")
    q_s = np.array([0.3, -1.0, 0.0, -0.5, 0.0, 0.2])
    assert abs(np.linalg.det(np.array(ur5.function("jacobian", frame="body")(q_s)))) < 1e-12
    T = np.array(fk(q_s))
    for backend in ("casadi", "c"):
        if backend == "c":
            from symkin.toolchain import find_compiler as compiler
            if compiler() is None:
                continue
        res = symkin.ik(ur5, T, backend=backend)
        assert res.success
        assert np.allclose(np.array(fk(res.q)), T, atol=2e-5)
    T_near = np.array(fk(q_s + 0.2))
    res = symkin.ik(ur5, T_near, q0=q_s, method="newton", max_attempts=1, time_budget=60.0)
    assert not res.success and np.allclose(res.q, q_s)


@pytest.mark.parametrize("where", ["target", "q0"])
def test_nan_input_is_a_value_error(ur5, where):
    T = np.array(ur5.function("fk")(np.zeros(6)))
    q0 = np.zeros(6)
    if where == "target":
        T[1, 3] = np.nan
    else:
        q0[2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        symkin.ik(ur5, T, q0=q0)


def test_bad_targets_and_options(ur5):
    with pytest.raises(ValueError, match="4x4"):
        symkin.ik(ur5, np.eye(3))
    T = np.eye(4)
    T[0, 0] = 2.0
    with pytest.raises(ValueError, match="rigid"):
        symkin.ik(ur5, T)
    with pytest.raises(ValueError, match="6 joints"):
        symkin.ik(ur5, np.eye(4), q0=[0, 0])
    with pytest.raises(ValueError, match="unknown IK method"):
        symkin.ik(ur5, np.eye(4), method="magic")
    free = symkin.load("planar2r").with_parameters({"a1": None})
    with pytest.raises(ValueError, match="a1"):
        symkin.ik(free, np.eye(4))


def test_symkin_ik_stays_callable_and_reproducible(ur5):
    T = np.array(ur5.function("fk")([0.1, -1.2, 1.0, 0.3, 0.8, -0.4]))
    a = symkin.ik(ur5, T, q0=np.full(6, 2.5))
    b = symkin.ik(ur5, T, q0=np.full(6, 2.5))   # symkin.ik stays the function after the first call
    assert np.array_equal(a.q, b.q) and a.iterations == b.iterations
    from symkin.inverse_kinematics import IKMethod
    assert callable(symkin.ik) and not isinstance(symkin.ik, type(symkin))
    assert IKMethod("lm") is IKMethod.LM


# ----------------------------------------------------------------------------
# symkin ik


def run_cli(capsys, *argv):
    code = cli.main(["ik", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_pose_json(capsys, ur5):
    q = [0.2, -1.1, 1.3, -0.4, 1.0, 0.5]
    T = np.array(ur5.function("fk")(q))
    rpy = lie.matrix_to_rpy(T[:3, :3], NUMPY)
    pose = ",".join(repr(float(v)) for v in [*T[:3, 3], *np.ravel(rpy)])
    code, out, err = run_cli(capsys, "ur5", "--pose", pose, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert set(d) >= {"robot", "success", "q", "position_error", "rotation_error", "iterations", "time_s"}
    assert d["robot"] == "ur5" and d["success"] is True and len(d["q"]) == 6
    assert np.allclose(np.array(ur5.function("fk")(d["q"])), T, atol=2e-5)
    assert d["position_error"] < TOL and d["rotation_error"] < TOL


def test_cli_pose_is_rz_ry_rx(capsys, ur5):
    """--pose X,Y,Z,ROLL,PITCH,YAW means R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll, pitch, yaw = 0.3, 2.5, -0.7
    code, out, _ = run_cli(capsys, "ur5", "--pose", f"0.3,0.2,0.4,{roll},{pitch},{yaw}", "--json")
    assert code == 0
    T = np.array(ur5.function("fk")(json.loads(out)["q"]))
    R = lie.Rz(yaw, NUMPY) @ lie.Ry(pitch, NUMPY) @ lie.Rx(roll, NUMPY)
    assert np.allclose(T[:3, :3], R, atol=2e-5) and np.allclose(T[:3, 3], [0.3, 0.2, 0.4], atol=2e-5)


def test_cli_target_q_text_and_q0(capsys):
    code, out, _ = run_cli(capsys, "panda", "--target-q", "0.1,0.2,0.3,-1.5,0.1,1.2,0.4", "--q0",
                           "0,0,0,-1,0,1,0")
    assert code == 0
    assert "success: true" in out and "position_error" in out


def test_cli_unreachable_exits_1_with_best_q(capsys):
    code, out, err = run_cli(capsys, "ur5", "--pose", "3,0,0.2,0,0,0", "--json", "--time-budget", "0.05")
    assert code == 1
    assert "Traceback" not in err
    d = json.loads(out)
    assert d["success"] is False and len(d["q"]) == 6 and d["position_error"] > 2.0


@pytest.mark.parametrize("argv, message", [
    (["ur5", "--pose", "nan,0,0,0,0,0"], "--pose"),
    (["ur5", "--pose", "0,0,0"], "6 numbers"),
    (["ur5", "--target-q", "0,0"], "--target-q"),
    (["ur5", "--target-q", "0,0,0,0,0,0", "--q0", "0,nan,0,0,0,0"], "--q0"),
    (["ur5", "--pose", "0.3,0,0.3,0,0,0", "--target-q", "0,0,0,0,0,0"], "not allowed"),
    (["ur5"], "give --pose, --target-q or --target"),
    (["ur5", "--pose", "0.3,0,0.3,0,0,0", "--method", "magic"], "invalid choice"),
    (["nosuchrobot", "--pose", "0.3,0,0.3,0,0,0"], "unknown robot"),
    (["panda", "--pose", "0.3,0,0.3,0,0,0", "--method", "newton"], "square"),
])
def test_cli_bad_input_exits_2(capsys, argv, message):
    code, out, err = run_cli(capsys, *argv)
    assert code == 2
    assert err.startswith("error:") and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_cli_urdf_with_tip(capsys):
    path = urdf("panda_description/urdf/panda.urdf")
    code, out, err = run_cli(capsys, str(path), "--tip", "panda_link8", "--target-q", "0.1,0.2,0.3,-1.5,0.1,1.2,0.4",
                             "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["robot"] == "panda" and d["success"] is True and len(d["q"]) == 7


def test_cli_singular_target_is_solved(capsys):
    """The UR5 stretched with its wrist singular (q3 = q5 = 0): reached, exit 0."""
    code, out, err = run_cli(capsys, "ur5", "--target-q", "0.3,-1.0,0,-0.5,0,0.2", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["success"] is True and d["position_error"] < TOL and d["rotation_error"] < TOL


@pytest.mark.parametrize("method", ["newton", "pinv", "transpose", "dls", "analytic"])
def test_methods_without_the_fast_path_compile_nothing(method, monkeypatch):
    """The textbook methods and the closed form never run the damped-least-squares step, so their first
    solve on a robot picks no backend and builds no compiled C solver (it would cost a compiler run)."""
    from symkin.inverse_kinematics import c_solver

    def no_compile(robot):
        raise AssertionError(f"method {method!r} built the compiled C solver")
    monkeypatch.setattr(c_solver, "solver", no_compile)
    robot = symkin.load("puma560")           # a fresh robot: nothing cached
    q = np.array([0.3, -0.6, 0.4, 0.2, 0.7, -0.3])
    T = np.array(robot.function("fk")(q))
    res = symkin.ik(robot, T, q0=q + 0.05, method=method, max_attempts=1)
    assert res.method == method and res.iterations >= (method != "analytic")
    # Jacobian transpose is slow near the end: it need not reach 1e-10 in its 100 iterations
    assert res.success if method != "transpose" else res.position_error < 1e-3
    assert ("ik", "backend_auto") not in robot.memo
