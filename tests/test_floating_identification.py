"""The regressor ``tau = Y(q, v, a) pi`` and the base parameters of a floating-base robot, against
Pinocchio on example-robot-data's solo12 with a free flyer (``JointModelFreeFlyer``):

* ``Y pi`` equals ``pin.rnea`` (the six base rows are the base wrench) and symkin's ``tau``;
* ``Y``'s inertial columns equal ``computeJointTorqueRegressor`` column for column (the base body's
  ten first: Pinocchio's order mapped by ``PINOCCHIO_ORDER``);
* the number of base parameters without the drive columns equals the numerical rank of Pinocchio's
  regressor stacked over 60 random states, and ``Y_b pi_b = tau``.

Seeded states; tolerances 1e-9 relative (``Y pi``, ``Y``), rank by singular values above 1e-9 of the
largest."""
from __future__ import annotations

import numpy as np
import pytest

import helpers
import symkin
from robot_data import urdf
from symkin.identification import parameters as par

pin = pytest.importorskip("pinocchio")
TOL = 1e-9


@pytest.fixture(scope="module")
def solo():
    path = str(urdf("solo_description/robots/solo12.urdf"))
    robot = symkin.load(path, floating_base=True)
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    assert robot.joint_names[1:] == list(model.names[2:])     # the same q and v layout
    return robot, model, model.createData()


def relerr(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(1.0, np.abs(b).max()))


def test_regressor_vs_pinocchio(solo):
    r, model, data = solo
    Y = r.numeric("regressor")
    pi = par.numeric_values(r)
    lay = par.layout(r)
    assert lay.drive[0] == () and len(pi) == 10 * 13 + 4 * 12      # no drive on the free-flyer
    cols = [lay.body[i][k] for i in range(len(r.joints)) for k in par.PINOCCHIO_ORDER]
    tau = r.numeric("tau")
    rng = np.random.default_rng(2)
    for _ in range(3):
        q = r.random_configuration(rng)
        v, a = rng.uniform(-2, 2, (2, r.nv))
        Yq = Y(q, v, a)
        assert Yq.shape == (18, len(pi))
        assert relerr(Yq @ pi, pin.rnea(model, data, q, v, a)) < TOL
        assert relerr(Yq @ pi, tau(q, v, a)) < TOL
        assert relerr(Yq[:, cols], pin.computeJointTorqueRegressor(model, data, q, v, a)) < TOL


def test_base_parameters_vs_pinocchio_rank(solo):
    r, model, data = solo
    rng = np.random.default_rng(4)
    W = np.vstack([pin.computeJointTorqueRegressor(model, data, r.random_configuration(rng),
                                                   *rng.uniform(-2, 2, (2, r.nv))) for _ in range(60)])
    s = np.linalg.svd(W, compute_uv=False)
    rank = int(np.sum(s > 1e-9 * s[0]))
    inertial = r.base_parameters(numeric=True, friction=False, rotor=False)
    assert inertial.count == rank
    full = r.base_parameters(numeric=True)
    assert full.count == rank + 4 * 12           # each joint's Ia, fv, fc, off identifiable on top
    Yb, pib = r.numeric("base_regressor"), full.numeric_values()
    q = r.random_configuration(rng)
    v, a = rng.uniform(-2, 2, (2, r.nv))
    assert relerr(Yb(q, v, a) @ pib, r.numeric("tau")(q, v, a)) < TOL


#: the hopper with viscous and Coulomb friction on its first joint (identified too)
HOPPER = helpers.HOPPER.replace("d: 0.1, theta: 0,", "d: 0.1, theta: 0, friction: {viscous: 0.3, coulomb: 0.1},")
assert "friction" in HOPPER


@pytest.fixture(scope="module")
def hopper_data(tmp_path_factory):
    """A floating robot and a CSV of its exact torques (base wrench rows included) at random states."""
    d = tmp_path_factory.mktemp("floating_identify")
    spec, r, states = helpers.floating_log(d, HOPPER, 8, 60, file="data.csv", torques=True)
    return spec, r, d, states


def test_identify_floating_recovers_base_parameters(capsys, hopper_data):
    import json
    from helpers import run
    spec, r, d, _ = hopper_data
    rc, out, err = run(capsys, "identify", str(spec), str(d / "data.csv"), "--json")
    assert rc == 0, err
    got = json.loads(out)
    bp = r.base_parameters(numeric=True)
    theta = np.array([p["value"] for p in got["base_parameters"]])
    assert [p["name"] for p in got["base_parameters"]] == bp.names
    assert relerr(theta, bp.numeric_values()) < 1e-7
    assert got["joints"][:6] == [f"root_joint_{x}" for x in ("vx", "vy", "vz", "wx", "wy", "wz")]


def test_identify_floating_refusals(capsys, hopper_data):
    from helpers import one_error, run
    from symkin.identification.data import write_csv
    spec, r, d, (Q, V, A, T) = hopper_data
    t = np.arange(len(Q)) * 0.01
    cases = {
        "joints_only.csv": ({"q": Q, "qd": V, "qdd": A, "tau": T[:, 6:]}, "the wrench on the base"),
        "no_rates.csv": ({"q": Q, "tau": T}, "not estimated from quaternions"),
        "short_q.csv": ({"q": Q[:, :8], "qd": V, "qdd": A, "tau": T}, "nq = 9"),
    }
    bad = Q.copy()
    bad[3, 3:7] *= 1.5
    cases["not_unit.csv"] = ({"q": bad, "qd": V, "qdd": A, "tau": T}, "line 5: the quaternion of joint 'root_joint'")
    for name, (cols, msg) in cases.items():
        write_csv(d / name, t, cols)
        rc, _, err = run(capsys, "identify", str(spec), str(d / name))
        assert rc == 2 and msg in one_error(err), (name, err)
    rc, _, err = run(capsys, "identify", str(spec), str(d / "data.csv"), "--out", str(d / "x.yaml"))
    assert rc == 2 and "floating base" in one_error(err)


def test_simulate_a_floating_trajectory(capsys, hopper_data):
    """``symkin simulate`` of a floating robot reads q_1..q_nq and qd, qdd of nv columns and writes its tau (the
    base wrench rows included; --friction on the joints, not on the base); a log of nq rate columns or none,
    a non-unit quaternion: one error line each. It refused the log ('q_1..q_9 (9 joints); the robot has 8
    joints'); symkin traj, excite and plan, for 1-DoF robots, say so (excite and plan were internal errors)."""
    from helpers import one_error, run
    from symkin.identification.data import write_csv
    spec, r, d, (Q, V, A, T) = hopper_data
    t = np.arange(len(Q)) * 0.01
    write_csv(d / "traj.csv", t, {"q": Q, "qd": V, "qdd": A})
    rc, _, err = run(capsys, "simulate", str(spec), str(d / "traj.csv"), "--out", str(d / "sim.csv"),
                     "--friction", "0.5,0.2")
    assert rc == 0, err
    table = np.loadtxt(d / "sim.csv", delimiter=",", skiprows=1)
    tau = table[:, -r.nv:]
    friction = np.r_[np.zeros(6), np.ones(2)] * (0.5 * V + 0.2 * np.sign(V))
    assert relerr(tau, np.array([r.numeric("tau", friction=False)(*s) for s in zip(Q, V, A)]) + friction) < TOL
    for name, cols, msg in (("rates_nq.csv", {"q": Q, "qd": np.c_[V, V[:, :1]], "qdd": A}, "give all 8 qd columns"),
                            ("no_rates.csv", {"q": Q}, "not a velocity")):
        write_csv(d / name, t, cols)
        rc, _, err = run(capsys, "simulate", str(spec), str(d / name), "--out", str(d / "x.csv"))
        assert rc == 2 and msg in one_error(err), (name, err)
    bad = Q.copy()
    bad[2, 3:7] *= 2
    write_csv(d / "bad.csv", t, {"q": bad, "qd": V, "qdd": A})
    rc, _, err = run(capsys, "simulate", str(spec), str(d / "bad.csv"), "--out", str(d / "x.csv"))
    assert rc == 2 and "row 3 (line 4): the quaternion of joint 'root_joint' has norm 2" in one_error(err)
    for argv in (["traj", str(spec), "--from", ",".join(map(str, Q[0])), "--to", ",".join(map(str, Q[1])),
                  "--out", str(d / "j.csv")], ["excite", str(spec), "--out", str(d / "e.csv")],
                 ["plan", str(spec), "--from", ",".join(map(str, Q[0])), "--to", ",".join(map(str, Q[1])),
                  "--out", str(d / "p.csv")]):
        rc, _, err = run(capsys, *argv)
        assert rc == 2 and "multi-DoF joints (nq = 9, nv = 8)" in one_error(err), err
