"""``symkin eval ROBOT QUANTITY --input LOG --out OUT`` of a floating-base robot (nq = 9, nv = 8): the
log's ``q_1..q_9`` hold the base position and unit quaternion, ``qd_*``, ``qdd_*`` the nv velocity
entries. The values equal symkin's single-state function (the CasADi path, itself checked against
Pinocchio in test_floating_pinocchio.py) row for row; a non-unit quaternion is an error naming the
row and line, a log with nv q columns names nq."""
from __future__ import annotations

import numpy as np
import pytest

import symkin
from helpers import HOPPER, floating_log, one_error, run
from symkin import batch
from symkin.identification.data import write_csv

SPEC = HOPPER


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    d = tmp_path_factory.mktemp("floating_eval")
    spec, r, states = floating_log(d, SPEC, 12, 40)
    return spec, r, d, states


def test_eval_input_floating(capsys, log):
    spec, r, d, (Q, V, A) = log
    out = d / "tau.csv"
    rc, _, err = run(capsys, "eval", str(spec), "tau", "--input", str(d / "log.csv"), "--out", str(out))
    assert rc == 0, err
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape == (len(Q), 1 + r.nv)
    tau = r.numeric("tau")
    want = np.array([tau(q, v, a) for q, v, a in zip(Q, V, A)])
    assert np.abs(table[:, 1:] - want).max() <= 1e-12 * np.abs(want).max()
    got = batch.evaluate(r, "M", {"q": Q})                   # arrays in memory: the same checks
    assert np.abs(got[7] - r.numeric("M")(Q[7])).max() < 1e-12


def test_eval_input_floating_errors(capsys, log):
    spec, r, d, (Q, V, A) = log
    t = np.arange(len(Q)) * 0.01
    bad = Q.copy()
    bad[6, 3:7] *= 0.5
    write_csv(d / "bad.csv", t, {"q": bad, "qd": V, "qdd": A})
    rc, _, err = run(capsys, "eval", str(spec), "tau", "--input", str(d / "bad.csv"), "--out", str(d / "x.csv"))
    assert rc == 2 and "row 7 (line 8): the quaternion of joint 'root_joint' has norm 0.5" in one_error(err)
    assert not (d / "x.csv").exists()
    write_csv(d / "short.csv", t, {"q": Q[:, :8], "qd": V, "qdd": A})
    rc, _, err = run(capsys, "eval", str(spec), "tau", "--input", str(d / "short.csv"), "--out", str(d / "y.csv"))
    assert rc == 2 and "no column q_9" in one_error(err) and "nq = 9" in err
    with pytest.raises(symkin.errors.InputError, match="norm 0.5"):
        batch.evaluate(r, "M", {"q": bad})
