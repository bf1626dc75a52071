"""The identification commands: eval of the regressors, derive --base-parameters, excite and identify
with good and bad input (one ``error:`` line, exit 2, nothing written)."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import symkin
from symkin.cli import main
from symkin.identification import data as dt


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_error(capsys, *argv, match=None):
    code, out, err = run(capsys, *argv)
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    if match:
        assert match in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def planar_data(tmp_path_factory):
    """A planar2r experiment: its own model's torques (tau function) on an excitation trajectory."""
    d = tmp_path_factory.mktemp("planar")
    robot = symkin.load("planar2r")
    traj = d / "traj.csv"
    assert main(["excite", "planar2r", "--out", str(traj), "--harmonics", "2", "--period", "4", "--rate", "50",
                 "--starts", "1"]) == 0
    arr = np.loadtxt(traj, delimiter=",", skiprows=1)
    t, q, qd, qdd = arr[:, 0], arr[:, 1:3], arr[:, 3:5], arr[:, 5:7]
    tau = robot.numeric("tau")
    T = np.array([tau(*x) for x in zip(q, qd, qdd)])
    T += np.random.default_rng(0).normal(size=T.shape) * 0.01
    path = d / "data.csv"
    dt.write_csv(path, t, {"q": q, "qd": qd, "qdd": qdd, "tau": T})
    return d, t, q, qd, qdd, T


def test_eval_regressor_and_base_regressor_json(capsys):
    code, out, _ = run(capsys, "eval", "planar2r", "regressor", "--q", "0.1,0.2", "--qd", "0.3,-0.4",
                       "--qdd", "0.5,0.6", "--json")
    Y = np.array(json.loads(out)["value"])
    assert code == 0 and Y.shape == (2, 28)
    robot = symkin.load("planar2r")
    _, pi = robot.standard_parameters(numeric=True)
    tau = robot.evaluate("tau", [0.1, 0.2], [0.3, -0.4], [0.5, 0.6])
    assert np.allclose(Y @ np.array(pi, float), tau, atol=1e-12)
    code, out, _ = run(capsys, "eval", "planar2r", "base_regressor", "--q", "0.1,0.2", "--qd", "0.3,-0.4",
                       "--qdd", "0.5,0.6", "--json")
    Yb = np.array(json.loads(out)["value"])
    assert Yb.shape == (2, 13)
    assert np.allclose(Yb @ robot.base_parameters(numeric=True).numeric_values(), tau, atol=1e-12)
    one_error(capsys, "eval", "planar2r", "regressor", "--q", "0.1,0.2", match="needs --qd")


@pytest.mark.parametrize("fmt,expect", [("text", "ZZ1R = Izz_1 + "), ("latex", r"\mathit{ZZ}_{1R} = I_{zz1}"),
                                        ("markdown", r"\mathit{ZZ}_{1R} = I_{zz1}")])
def test_derive_base_parameters(capsys, fmt, expect):
    code, out, _ = run(capsys, "derive", "planar2r", "--base-parameters", "--format", fmt)
    assert code == 0 and expect in out
    assert "Base parameters" in out and "13 base parameters of the 28" in out
    assert "Without effect on the dynamics (13)" in out
    assert "Jacobian" not in out            # only the section asked for


def test_excite_writes_the_trajectory_and_prints_the_condition_number(planar_data, capsys):
    d = planar_data[0]
    out = d / "t2.csv"
    code, text, _ = run(capsys, "excite", "planar2r", "--out", str(out), "--harmonics", "2", "--period", "4",
                        "--rate", "50", "--starts", "1", "--json")
    rep = json.loads(text)
    assert code == 0 and rep["samples"] == 200
    # the optimum is far better conditioned than the feasible random start it began from
    from symkin.identification import excitation as ex
    robot = symkin.load("planar2r")
    lo, hi, v, a = ex.limits(robot)
    X = ex._start(np.random.default_rng(0), 2, 2, 4.0, lo, hi, v, a).reshape(2, 5).T
    assert rep["cond"] < 0.2 * ex.condition_number(robot, ex.Excitation(X, 4.0, 2), 50)
    with open(out) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "q_1", "q_2", "qd_1", "qd_2", "qdd_1", "qdd_2"] and len(rows) == 201
    arr = np.array(rows[1:], float)
    assert np.all(arr[:, 1:3] <= np.array(robot.upper)) and np.all(arr[:, 1:3] >= np.array(robot.lower))
    assert np.all(np.abs(arr[:, 5:7]) <= 5.0 + 1e-9) and np.all(np.abs(arr[:, 3:5]) <= 1.0 + 1e-9)
    # seeded: the same trajectory again
    run(capsys, "excite", "planar2r", "--out", str(d / "t3.csv"), "--harmonics", "2", "--period", "4",
        "--rate", "50", "--starts", "1")
    assert (d / "t3.csv").read_text() == out.read_text()


#: cond(Y_b) of ``symkin excite planar2r --rate 100 --starts 1`` (the default criterion, harmonics and
#: period) before the criterion changed (IPOPT on -log det C with the sign of the Coulomb column; 5.148
#: with the default 3 starts): the trajectory may not be worse
PLANAR2R_COND_BEFORE = 5.0992


def test_a_default_excite_prints_the_cond_of_what_it_wrote_and_is_no_worse_than_before(tmp_path, capsys):
    """The printed cond is the written trajectory's, recomputed here from the CSV alone (the numeric base
    regressor row by row, unit columns, NumPy's SVD: none of excite's sampling, smoothing or criterion),
    to 1e-9; it is at most the previous method's; the limits and the rest at t = 0 hold on every row."""
    out = tmp_path / "t.csv"
    code, text, _ = run(capsys, "excite", "planar2r", "--out", str(out), "--rate", "100", "--starts", "1", "--json")
    rep = json.loads(text)
    assert code == 0 and rep["samples"] == 1000
    robot = symkin.load("planar2r")
    arr = np.loadtxt(out, delimiter=",", skiprows=1)
    q, qd, qdd = arr[:, 1:3], arr[:, 3:5], arr[:, 5:7]
    Yb = robot.numeric("base_regressor")
    W = np.vstack([np.asarray(Yb(*x), float) for x in zip(q, qd, qdd)])
    W = W / np.linalg.norm(W, axis=0)
    s = np.linalg.svd(W, compute_uv=False)
    cond = s[0] / s[-1]
    assert abs(rep["cond"] / cond - 1) < 1e-9, (rep["cond"], cond)
    assert cond <= PLANAR2R_COND_BEFORE, cond
    span = np.array(robot.upper) - np.array(robot.lower)
    assert np.all(q <= np.array(robot.upper) - 0.05 * span + 1e-9)
    assert np.all(q >= np.array(robot.lower) + 0.05 * span - 1e-9)
    assert np.all(np.abs(qd) <= 1.0 + 1e-9) and np.all(np.abs(qdd) <= 5.0 + 1e-9)
    assert np.abs(qd[0]).max() < 1e-12 and np.abs(qdd[0]).max() < 1e-12


def test_identify_text_report(planar_data, capsys):
    d = planar_data[0]
    code, out, _ = run(capsys, "identify", "planar2r", str(d / "data.csv"), "--method", "wls")
    assert code == 0
    assert "wls on 200 samples" in out and "cond(Y_b)" in out and "ZZ1R" in out and "rel std" in out
    assert "residual RMS per joint: q1" in out


def test_identify_out_writes_a_spec_symkin_loads(planar_data, capsys, tmp_path):
    d = planar_data[0]
    spec = tmp_path / "planar2r_identified.yaml"
    code, out, _ = run(capsys, "identify", "planar2r", str(d / "data.csv"), "--method", "physical", "--out",
                       str(spec), "--json")
    assert code == 0 and json.loads(out)["out"] == str(spec)
    robot = symkin.load(str(spec))
    assert robot.n == 2 and robot.joints[0].link.mass > 0
    assert robot.joints[1].friction_offset is not None
    M = robot.numeric("M")
    assert np.linalg.eigvalsh(M([0.3, -1.0]))[0] > 0


def write(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return str(path)


def test_identify_bad_input(planar_data, capsys, tmp_path):
    d, t, q, qd, qdd, T = planar_data
    full = ["t", "q_1", "q_2", "qd_1", "qd_2", "qdd_1", "qdd_2", "tau_1", "tau_2"]
    rows = np.column_stack([t, q, qd, qdd, T]).tolist()
    # a missing column
    p = write(tmp_path / "a.csv", full[:-1], [r[:-1] for r in rows])
    one_error(capsys, "identify", "planar2r", p, match="tau_1..tau_1 (1 joints); the robot has 2 joints")
    # the wrong joint count
    p = write(tmp_path / "b.csv", ["t", "q_1", "q_2", "q_3", "tau_1", "tau_2", "tau_3"],
              [[r[0], r[1], r[2], 0.0, r[7], r[8], 0.0] for r in rows])
    one_error(capsys, "identify", "planar2r", p, match="q_1..q_3 (3 joints); the robot has 2 joints")
    # a NaN row
    bad = [list(r) for r in rows]
    bad[7][2] = float("nan")
    p = write(tmp_path / "c.csv", full, bad)
    one_error(capsys, "identify", "planar2r", p, match="line 9, column q_2: nan is not a finite number")
    # too few samples: says how many are needed
    p = write(tmp_path / "d.csv", full, rows[:5])
    one_error(capsys, "identify", "planar2r", p, match="needs at least 7")
    # a trajectory that leaves joint 2 still: its parameters are not excited, and named
    still = [list(r) for r in rows]
    for r in still:
        r[2], r[4], r[6] = 0.3, 0.0, 0.0
    p = write(tmp_path / "e.csv", full, still)
    msg = one_error(capsys, "identify", "planar2r", p, match="does not excite the base parameters")
    assert "IA2, FV2, FC2 (rank 10 of 13)" in msg        # ZZ2 still acts on joint 1
    # no t column; not a number; time going back
    p = write(tmp_path / "f.csv", full[1:], [r[1:] for r in rows])
    one_error(capsys, "identify", "planar2r", p, match="no column 't'")
    bad = [list(r) for r in rows]
    bad[3][1] = "abc"
    p = write(tmp_path / "g.csv", full, bad)
    one_error(capsys, "identify", "planar2r", p, match="line 5, column q_1: 'abc' is not a number")
    bad = [list(r) for r in rows]
    bad[3][0] = bad[2][0]
    p = write(tmp_path / "h.csv", full, bad)
    one_error(capsys, "identify", "planar2r", p, match="does not increase")
    # rates: both or neither; estimating needs a uniform rate
    p = write(tmp_path / "i.csv", full[:5] + full[7:], [r[:5] + r[7:] for r in rows])
    one_error(capsys, "identify", "planar2r", p, match="give both qd_i and qdd_i columns")
    nonuni = [[r[0] * (1 + 0.1 * (k % 2) / max(len(rows), 1)) + (0.003 if k % 3 == 0 else 0.0)] + r[1:3] + r[7:]
              for k, r in enumerate(rows)]
    p = write(tmp_path / "j.csv", ["t", "q_1", "q_2", "tau_1", "tau_2"], nonuni)
    one_error(capsys, "identify", "planar2r", p, match="not uniformly sampled")
    # options
    good = str(d / "data.csv")
    one_error(capsys, "identify", "planar2r", good, "--out", str(tmp_path / "x.urdf"), match="written as .yaml or .yml")
    one_error(capsys, "identify", "planar2r", good, "--plot", str(tmp_path / "x.jpg"), match="PNG")
    one_error(capsys, "identify", "planar2r", good, "--method", "magic", match="invalid choice")
    one_error(capsys, "identify", "planar2r", str(tmp_path / "nope.csv"), match="no such file")
    assert not (tmp_path / "x.urdf").exists()


def test_excite_bad_input(capsys, tmp_path):
    one_error(capsys, "excite", "planar2r", "--out", str(tmp_path / "t.txt"), match="CSV")
    one_error(capsys, "excite", "planar2r", "--out", str(tmp_path / "t.csv"), "--harmonics", "0", match="at least 1")
    one_error(capsys, "excite", "planar2r", "--out", str(tmp_path / "t.csv"), "--period", "-1", match="positive")
    one_error(capsys, "excite", "planar2r", "--out", str(tmp_path / "no" / "t.csv"), match="does not exist")
    assert not (tmp_path / "t.csv").exists()
