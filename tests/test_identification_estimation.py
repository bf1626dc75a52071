"""Identification end to end on simulated data, against Pinocchio.

For the UR5 and the Panda (example-robot-data URDFs): an excitation trajectory from ``excite``
(short: 2 harmonics, 6 s at 100 Hz), torques from Pinocchio's ``rnea`` on the *true* URDF plus known
viscous and Coulomb friction plus Gaussian noise of 1 % of each joint's torque range; the robot given
to ``identify`` is the same URDF with its masses and inertia tensors scaled by random factors in
[0.6, 1.4], per link (a wrong CAD guess: only the physical fit's prior sees it). Checked:

* ``ls``, ``wls`` and ``physical`` predict the torques of a *different* trajectory (other Fourier
  coefficients) within the noise level: RMS(prediction - noiseless truth) below the noise's standard
  deviation on every joint;
* ``physical``: every body's pseudo-inertia is positive definite, the written model loads, and its
  mass matrix is symmetric positive definite at 50 random configurations;
* through the command line (UR5): excite -> CSV -> identify --method physical --out --plot --json;
* rates estimated from positions (no qd/qdd columns; zero-phase filter and central differences).
"""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import robot_data
from robot_data import ARMS
from test_identification_regressor import arm

from symkin.cli import main
from symkin.identification import data as dt
from symkin.identification import estimation as est
from symkin.identification import excitation as ex
from symkin.io import identified as output
from symkin.identification import parameters as par
from symkin.identification.base_parameters import base_parameters
from symkin.io import load
from symkin.io.urdf import load_urdf_text

pin = pytest.importorskip("pinocchio")

RATE, PERIOD = 100.0, 6.0


class Bench:
    """A simulated identification experiment on one arm (built once per module)."""

    def __init__(self, arm_id, seed=5):
        from test_dynamics_pinocchio import pinocchio_state
        self.truth, self.model = arm(arm_id)
        _, rel, base, tip = next(a for a in ARMS if a[0] == arm_id)
        rng = np.random.default_rng(seed)

        root = ET.fromstring(robot_data.urdf(rel).read_text())
        for inertial in root.iter("inertial"):          # each link's mass and inertia tensor scaled
            m, inertia = inertial.find("mass"), inertial.find("inertia")
            m.set("value", repr(float(m.get("value")) * rng.uniform(0.6, 1.4)))
            f = rng.uniform(0.6, 1.4)
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                inertia.set(k, repr(float(inertia.get(k, 0)) * f))
        self.robot = load_urdf_text(ET.tostring(root, encoding="unicode"), origin=rel, base=base, tip=tip)
        n = self.robot.n
        self.fv, self.fc = rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, n)
        data = self.model.createData()

        def simulate(q, qd, qdd):
            tau = np.zeros_like(q)
            for k in range(len(q)):
                qp, cols = pinocchio_state(self.truth, self.model, q[k])
                v, a = np.zeros(self.model.nv), np.zeros(self.model.nv)
                v[cols], a[cols] = qd[k], qdd[k]
                tau[k] = pin.rnea(self.model, data, qp, v, a)[cols]
            return tau + self.fv * qd + self.fc * np.sign(qd)
        self.simulate = simulate
        # D-optimal (the smallest confidence ellipsoid of the parameters, what a prediction's accuracy
        # depends on; the criterion this experiment was designed with), not excite's default "cond"
        self.excitation = ex.excite(self.robot, harmonics=2, period=PERIOD, rate=RATE, seed=1, starts=1,
                                    samples=30, max_iter=40, criterion="logdet")
        t, q, qd, qdd = self.excitation.sample(RATE)
        tau0 = simulate(q, qd, qdd)
        self.sigma = 0.01 * (tau0.max(axis=0) - tau0.min(axis=0))
        self.tau = tau0 + rng.normal(size=tau0.shape) * self.sigma
        self.samples = dt.Samples(t, q, qd, qdd, self.tau)
        # a different trajectory: other (random, feasible) Fourier coefficients
        lo, hi, vmax, amax = ex.limits(self.robot)
        K = 3
        X = ex._start(np.random.default_rng(seed + 100), n, K, PERIOD, lo, hi, vmax, amax).reshape(n, 2 * K + 1).T
        other = ex.Excitation(X * np.r_[1.0, np.full(2 * K, 2.5)][:, None], PERIOD, K)
        self.check = other.sample(RATE)
        self.check_truth = simulate(*self.check[1:])

    def prediction_error(self, theta):
        _, q, qd, qdd = self.check
        B = base_parameters(self.robot, numeric=True, exact=False)
        W = est.base_regressor_rows(self.robot, dt.Samples(self.check[0], q, qd, qdd, self.check_truth), B)
        return np.sqrt(np.mean(((W @ theta).reshape(-1, self.robot.n) - self.check_truth) ** 2, axis=0))


_BENCHES = {}


def bench(arm_id):
    if arm_id not in _BENCHES:
        _BENCHES[arm_id] = Bench(arm_id)
    return _BENCHES[arm_id]


def assert_spd_everywhere(robot, states=50):
    M = robot.numeric("M")
    rng = np.random.default_rng(11)
    lo = np.maximum(np.array(robot.lower), -np.pi)
    hi = np.minimum(np.array(robot.upper), np.pi)
    for _ in range(states):
        A = M(rng.uniform(lo, hi))
        assert np.allclose(A, A.T, atol=1e-12)
        assert np.linalg.eigvalsh(A)[0] > 0


@pytest.mark.parametrize("arm_id", ["ur5", "panda"])
@pytest.mark.parametrize("method", ["ls", "wls", "physical"])
def test_identified_parameters_predict_another_trajectory_within_the_noise(arm_id, method):
    b = bench(arm_id)
    fit = est.identify(b.robot, b.samples, method)
    assert fit.cond < 100
    assert np.all(fit.residual_rms < 1.5 * b.sigma)
    err = b.prediction_error(fit.theta)
    assert np.all(err < b.sigma), (err / b.sigma)
    if method == "physical":
        assert output.check_pd(fit.standard, b.robot) == []


@pytest.mark.parametrize("arm_id", ["ur5", "panda"])
def test_physical_model_loads_with_positive_definite_inertias_and_spd_mass_matrix(arm_id, tmp_path):
    b = bench(arm_id)
    fit = est.identify(b.robot, b.samples, "physical")
    path = tmp_path / f"{arm_id}_identified.urdf"
    with pytest.warns(UserWarning, match="rotor inertia"):
        output.write_model(b.robot, fit.standard, path, "test")
    robot = load(str(path), tip=b.robot.tip_link)
    assert robot.n == b.robot.n
    for j in robot.joints:
        assert j.link.mass > 0
        assert np.linalg.eigvalsh(np.array(j.link.inertia, float))[0] > 0
    assert_spd_everywhere(robot)
    # the written model's friction is the identified one, its inertials the identified bodies
    _, pi = robot.standard_parameters(numeric=True)
    body = [c for cols in par.layout(robot).body for c in cols]
    assert np.allclose(np.array(pi, float)[body], fit.standard[body], rtol=1e-9, atol=1e-9)


def test_identify_command_line_end_to_end(tmp_path, capsys):
    b = bench("ur5")
    tip = next(a for a in ARMS if a[0] == "ur5")[3]
    urdf = tmp_path / "ur5_cad.urdf"
    urdf.write_text(b.robot.source.split("\n<!-- symkin chain:")[0])
    traj = tmp_path / "traj.csv"
    assert main(["excite", str(urdf), "--tip", tip, "--out", str(traj), "--harmonics", "2", "--period", "6",
                 "--rate", "100", "--starts", "1", "--samples", "30"]) == 0
    import csv
    with open(traj) as fh:
        rows = list(csv.reader(fh))
    n = b.robot.n
    assert rows[0] == ["t"] + [f"{k}_{i}" for k in ("q", "qd", "qdd") for i in range(1, n + 1)]
    arr = np.array(rows[1:], float)
    t, q, qd, qdd = arr[:, 0], arr[:, 1:1 + n], arr[:, 1 + n:1 + 2 * n], arr[:, 1 + 2 * n:]
    assert len(t) == 600 and np.allclose(qd[0], 0) and np.allclose(qdd[0], 0)
    tau = b.simulate(q, qd, qdd) + np.random.default_rng(3).normal(size=q.shape) * b.sigma
    data = tmp_path / "measured.csv"
    dt.write_csv(data, t, {"q": q, "qd": qd, "qdd": qdd, "tau": tau})
    out, plot = tmp_path / "ur5_identified.urdf", tmp_path / "fit.png"
    capsys.readouterr()
    assert main(["identify", str(urdf), str(data), "--tip", tip, "--method", "physical", "--out", str(out),
                 "--plot", str(plot), "--json"]) == 0
    captured = capsys.readouterr()
    assert "warning: URDF has no field for the rotor inertia" in captured.err
    rep = json.loads(captured.out)
    assert rep["robot"] == b.robot.name and rep["method"] == "physical" and rep["samples"] == 600
    assert len(rep["residual_rms"]) == n and np.all(np.array(rep["residual_rms"]) < 1.5 * b.sigma)
    names = [p["name"] for p in rep["base_parameters"]]
    assert names == base_parameters(b.robot, numeric=True, exact=False).names
    assert {"value", "std", "rel_std"} <= set(rep["base_parameters"][0])
    assert len(rep["standard_parameters"]) == 14 * n
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert_spd_everywhere(load(str(out), tip=tip))


def test_rates_estimated_from_positions():
    """Without qd/qdd columns: 4th-order zero-phase filter at 10 Hz and central differences on a
    0.33 Hz trajectory sampled at 500 Hz: the estimated rates are accurate enough that ls still predicts
    within the noise level."""
    b = bench("ur5")
    e = b.excitation
    t, q, qd, qdd = e.sample(500.0)
    tau = b.simulate(q, qd, qdd)
    tau = tau + np.random.default_rng(9).normal(size=tau.shape) * b.sigma
    S = dt.estimate_rates(t, q, tau)
    assert S.estimated and S.cutoff == 10.0 and S.N == len(t) - 2 * dt.EDGE
    assert np.abs(S.qd - qd[dt.EDGE:-dt.EDGE]).max() < 1e-3 * np.abs(qd).max()
    fit = est.identify(b.robot, S, "ls")
    assert np.all(b.prediction_error(fit.theta) < b.sigma)


def test_a_urdf_chain_written_as_a_poe_spec_has_the_same_dynamics(tmp_path):
    """``--out x.yaml`` for a URDF robot: a poe spec whose mass matrix, gravity and inverse dynamics
    (friction and rotor included) equal those of the URDF written with the same parameters."""
    b = bench("ur5")
    fit = est.identify(b.robot, b.samples, "physical")
    yml, urdf = tmp_path / "ur5.yaml", tmp_path / "ur5.urdf"
    output.write_model(b.robot, fit.standard, yml)
    with pytest.warns(UserWarning):
        output.write_model(b.robot, fit.standard, urdf)
    spec, urdf_robot = load(str(yml)), load(str(urdf), tip=b.robot.tip_link)
    assert spec.convention.value == "poe" and spec.n == b.robot.n
    rng = np.random.default_rng(4)
    f_spec, f_urdf = spec.numeric("tau"), urdf_robot.numeric("tau", friction=False)
    Ia = fit.standard[[c[0] for c in par.layout(b.robot).drive]]
    fv, fc, off = (fit.standard[[c[k] for c in par.layout(b.robot).drive]] for k in (1, 2, 3))
    for _ in range(5):
        q, qd, qdd = rng.uniform(-2, 2, (3, b.robot.n))
        want = f_urdf(q, qd, qdd) + Ia * qdd + fv * qd + fc * np.sign(qd) + off
        assert np.allclose(f_spec(q, qd, qdd), want, rtol=1e-9, atol=1e-9)
