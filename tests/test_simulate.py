"""``symkin init`` and ``symkin simulate``: the template spec loads and is never overwritten; the simulated
torques are the textbook 2R dynamics plus the stated friction and seeded noise, and ``identify``
recovers the simulated parameters within the noise."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from helpers import one_error, run
import symkin
from symkin.identification.data import write_csv

# planar2r (symkin/robots/planar2r.yaml); gravity along -y
A1, LC1, LC2, M1, M2, I1, I2, G = 1.0, 0.5, 0.4, 1.0, 0.8, 0.0833, 0.0427, 9.81


def textbook_tau(q, qd, qdd):
    """Spong, Hutchinson & Vidyasagar, Example 7.3 (the two-link planar arm), row by row."""
    q1, q2 = q
    c2 = math.cos(q2)
    m11 = M1 * LC1 ** 2 + M2 * (A1 ** 2 + LC2 ** 2 + 2 * A1 * LC2 * c2) + I1 + I2
    m12 = M2 * (LC2 ** 2 + A1 * LC2 * c2) + I2
    m22 = M2 * LC2 ** 2 + I2
    h = -M2 * A1 * LC2 * math.sin(q2)
    g1 = (M1 * LC1 + M2 * A1) * G * math.cos(q1) + M2 * LC2 * G * math.cos(q1 + q2)
    g2 = M2 * LC2 * G * math.cos(q1 + q2)
    return [m11 * qdd[0] + m12 * qdd[1] + h * qd[1] ** 2 + 2 * h * qd[0] * qd[1] + g1,
            m12 * qdd[0] + m22 * qdd[1] - h * qd[0] ** 2 + g2]


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory):
    """Two joints, three harmonics each, 8 s at 100 Hz, analytic rates."""
    d = tmp_path_factory.mktemp("simulate")
    t = np.arange(0, 8, 0.01)
    w = 2 * math.pi / 4
    amp = np.array([[0.6, 0.3, 0.2], [0.7, -0.4, 0.25]])
    q = np.zeros((len(t), 2)); qd = np.zeros_like(q); qdd = np.zeros_like(q)
    for j in range(2):
        for k, a in enumerate(amp[j], start=1):
            q[:, j] += a * np.sin(k * w * t + j)
            qd[:, j] += a * k * w * np.cos(k * w * t + j)
            qdd[:, j] -= a * (k * w) ** 2 * np.sin(k * w * t + j)
    write_csv(d / "traj.csv", t, {"q": q, "qd": qd, "qdd": qdd})
    return d, t, q, qd, qdd


def read(path):
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    header = open(path).readline().strip().split(",")
    return header, data


def test_noise_free_is_the_textbook_dynamics(trajectory, capsys):
    d, t, q, qd, qdd = trajectory
    rc, out, err = run(capsys, "simulate", "planar2r", str(d / "traj.csv"), "--out", str(d / "exact.csv"))
    assert rc == 0 and out == "" and err.splitlines()[-1] == f"wrote {d / 'exact.csv'}"
    header, data = read(d / "exact.csv")
    assert header == ["t", "q_1", "q_2", "qd_1", "qd_2", "qdd_1", "qdd_2", "tau_1", "tau_2"]
    expected = np.array([textbook_tau(*x) for x in zip(q, qd, qdd)])
    assert np.allclose(data[:, 7:9], expected, atol=1e-10)


def test_friction_and_seeded_noise(trajectory, capsys):
    d, t, q, qd, qdd = trajectory
    args = ["simulate", "planar2r", str(d / "traj.csv"), "--friction", "0.3,0.2", "--noise", "0.05"]
    assert run(capsys, *args, "--out", str(d / "a.csv"))[0] == 0
    assert run(capsys, *args, "--out", str(d / "b.csv"))[0] == 0
    assert run(capsys, *args, "--seed", "1", "--out", str(d / "c.csv"))[0] == 0
    _, a = read(d / "a.csv"); _, b = read(d / "b.csv"); _, c = read(d / "c.csv")
    assert np.array_equal(a, b) and not np.array_equal(a, c)          # seeded
    rigid = np.array([textbook_tau(*x) for x in zip(q, qd, qdd)])
    e = a[:, 7:9] - rigid - 0.3 * qd - 0.2 * np.sign(qd)              # tau_f = fv qd + fc sign(qd)
    assert abs(e.mean()) < 0.01 and abs(e.std() - 0.05) < 0.005       # N(0, 0.05^2): 1600 samples


def test_identify_recovers_the_simulated_parameters(trajectory, capsys):
    d = trajectory[0]
    sigma = 0.05
    assert run(capsys, "simulate", "planar2r", str(d / "traj.csv"), "--friction", "0.3,0.2",
               "--noise", str(sigma), "--out", str(d / "measured.csv"))[0] == 0
    rc, out, _ = run(capsys, "identify", "planar2r", str(d / "measured.csv"), "--json")
    assert rc == 0
    fit = json.loads(out)
    robot = symkin.load("planar2r")
    B = robot.base_parameters(numeric=True)
    truth = dict(zip(map(str, B.names), B.numeric_values()))
    truth.update(FV1=0.3, FC1=0.2, FV2=0.3, FC2=0.2)
    got = {p["name"]: p for p in fit["base_parameters"]}
    assert set(got) == set(truth)
    for name, value in truth.items():
        p = got[name]
        assert abs(p["value"] - value) < 5 * p["std"] + 1e-9, (name, p, value)
        assert p["std"] < 0.05, (name, p)                     # the noise is small: every one is determined
    assert np.allclose(fit["residual_rms"], sigma, rtol=0.1)


def test_init_writes_a_spec_that_loads_and_never_overwrites(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, "init", "my_arm.yaml")
    assert rc == 0 and out == "" and err == "wrote my_arm.yaml\n"
    text = (tmp_path / "my_arm.yaml").read_text()
    assert text.count("#") > 15                              # commented
    robot = symkin.load("my_arm.yaml")
    assert robot.name == "my_arm" and robot.n == 3 and not robot.free_parameters
    rc, out, _ = run(capsys, "check", "my_arm.yaml")
    assert rc == 0 and "checks passed" in out
    (tmp_path / "my_arm.yaml").write_text(text + "# my edits\n")
    rc, _, err = run(capsys, "init", "my_arm.yaml")
    assert rc == 2 and "exists" in one_error(err)
    assert (tmp_path / "my_arm.yaml").read_text().endswith("# my edits\n")


@pytest.mark.parametrize("argv, message", [
    (["init", "arm.txt"], "a robot spec is a .yaml or .yml file"),
    (["simulate", "planar2r", "missing.csv"], "missing.csv: cannot read"),
    (["simulate", "planar2r", "TRAJ", "--noise", "-1"], "--noise"),
    (["simulate", "planar2r", "TRAJ", "--friction", "1"], "VISCOUS,COULOMB"),
    (["simulate", "planar2r", "TRAJ", "--out", "m.txt"], "CSV file"),
    (["simulate", "puma560", "TRAJ"], "the robot has 6 joints"),
])
def test_bad_input(trajectory, tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    argv = [str(trajectory[0] / "traj.csv") if a == "TRAJ" else a for a in argv]
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and message in one_error(err)
    assert not (tmp_path / "measured.csv").exists()
