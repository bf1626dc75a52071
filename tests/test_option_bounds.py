"""Bounded work from short inputs (docs/cli.md, "Bounds"): every size option is checked before anything is
allocated, every number reads as written, and no output holds inf or nan.

Each case here was an abort, an internal error, a hang or a silent one-sample output before:
``excite --harmonics 1000 --period 1 --rate 100`` aborted the process (std::bad_alloc, exit 134);
``--harmonics 100000``, ``--samples 100000000``, ``--period 1e6 --rate 10``, ``--seed -1``,
``plan --duration 1e300`` and ``plan --pose 1e308,...`` were internal errors; ``--rate 1e-9`` and
``--period 1e-300`` wrote a one-sample trajectory with exit 0; the identify CSVs below were
LinAlgError, singular matrices, csv.Error or MemoryError, or printed -inf/nan with exit 0; a
deeply nested manifest was a RecursionError; a 303-byte MJCF with ``<replicate count="20000">`` ran
MuJoCo's compiler for minutes, and an ``<include>`` of any XML file quoted its first element."""
from __future__ import annotations

import re

import numpy as np
import pytest

import symkin
from helpers import one_error, run
from symkin.identification import data as dt

EXCITE = ["excite", "planar2r", "--starts", "1"]
NOT_FINITE = re.compile(r"(?<![A-Za-z_])[-+]?(inf|nan|infinity)(?![A-Za-z_])", re.IGNORECASE)


@pytest.mark.parametrize("extra, message", [
    (["--harmonics", "1000", "--period", "1", "--rate", "100"], "--harmonics 1000: must be at least 1 and at most 50"),
    (["--harmonics", "100000"], "--harmonics"),
    (["--samples", "100000000"], "--samples"),
    (["--period", "1e6", "--rate", "10"], "--period"),
    (["--period", "3000", "--rate", "1000"], "at most 200000"),
    (["--seed", "-1"], "--seed"),
    (["--starts", "1000000"], "--starts"),
    (["--rate", "1e-9"], "samples per period"),
    (["--period", "1e-300"], "samples per period"),
    (["--period", "1", "--rate", "12", "--harmonics", "10"], "need at least 21"),
    (["--period", "1_0"], "not a number"),
    (["--harmonics", "\uff15"], "not an integer"),
    (["--max-acceleration", "1e308"], "--max-acceleration"),
])
def test_excite_sizes_are_bounded_before_any_work(extra, message, tmp_path, capsys):
    out = tmp_path / "t.csv"
    rc, _, err = run(capsys, *EXCITE, "--out", str(out), *extra)
    assert rc == 2 and message in one_error(err)
    assert not out.exists()


@pytest.mark.parametrize("extra, message", [
    (["--to", "0.5,0.5", "--duration", "1e300"], "--duration"),
    (["--pose", "1e308,0,0,0,0,0"], "--pose"),
    (["--pose", "0.5,0.2,0,0,0,1e308"], "--pose"),
    (["--to", "0.5,0.5", "--intervals", "100000"], "--intervals"),
    (["--to", "0.5,0.5", "--intervals", "1000", "--substeps", "20"], "--substeps"),
    (["--to", "0.5,0.5", "--max-iterations", "0"], "--max-iterations"),
    (["--to", "0.5,0.5", "--from-qd", "1e300,0"], "--from-qd"),
])
def test_plan_sizes_and_magnitudes_are_bounded(extra, message, capsys):
    rc, _, err = run(capsys, "plan", "planar2r", "--from", "0,0", "--quiet", *extra)
    assert rc == 2 and message in one_error(err)


# ------------------------------------------------------------------ identify CSVs


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """planar2r's own torques along a smooth motion: (t, q, qd, qdd, tau)."""
    robot = symkin.load("planar2r")
    t = np.linspace(0, 4, 120)
    q = np.stack([0.8 * np.sin(1.3 * t), 0.6 * np.sin(2.1 * t + 0.4)], axis=1)
    qd = np.stack([0.8 * 1.3 * np.cos(1.3 * t), 0.6 * 2.1 * np.cos(2.1 * t + 0.4)], axis=1)
    qdd = -q * np.array([1.3, 2.1]) ** 2
    tau = robot.numeric("tau")
    return t, q, qd, qdd, np.array([tau(*x) for x in zip(q, qd, qdd)])


def _csv(path, t, cols):
    header = ["t"] + [f"{k}_{i}" for k in cols for i in (1, 2)]
    rows = [",".join([repr(float(t[r]))] + [repr(float(v)) for k in cols for v in cols[k][r]]) for r in range(len(t))]
    path.write_text(",".join(header) + "\n" + "\n".join(rows) + "\n")
    return str(path)


def _identify_error(capsys, path, *extra):
    rc, out, err = run(capsys, "identify", "planar2r", path, *extra)
    assert rc == 2, (out, err)
    return one_error(err)


@pytest.mark.parametrize("value", [1e308, -1e308, 1e200])
def test_huge_samples_are_refused_naming_the_bound(value, good, tmp_path, capsys):
    t, q, qd, qdd, tau = good
    for name in ("q", "tau"):
        cols = {"q": q.copy(), "qd": qd, "qdd": qdd, "tau": tau.copy()}
        cols[name][7, 1] = value
        msg = _identify_error(capsys, _csv(tmp_path / f"{name}.csv", t, cols))
        assert f"column {name}_2" in msg and "1e+09" in msg and "line 9" in msg


def test_tiny_time_steps_and_cutoffs_are_refused(good, tmp_path, capsys):
    t, q, qd, qdd, tau = good
    path = _csv(tmp_path / "tiny.csv", t * 1e-300, {"q": q, "tau": tau})
    assert "time step" in _identify_error(capsys, path)
    path = _csv(tmp_path / "est.csv", t, {"q": q, "tau": tau})
    assert "--cutoff" in _identify_error(capsys, path, "--cutoff", "1e-300")


def test_a_huge_header_field_is_one_error(tmp_path, capsys):
    path = tmp_path / "wide.csv"
    path.write_text("t," + "x" * 200000 + ",q_1,q_2,tau_1,tau_2\n0,0,0,0,0,0\n")
    assert "header" in _identify_error(capsys, str(path))


def test_rows_beyond_the_bound_are_refused_before_parsing(good, tmp_path, capsys, monkeypatch):
    t, q, qd, qdd, tau = good
    path = _csv(tmp_path / "long.csv", t, {"q": q, "qd": qd, "qdd": qdd, "tau": tau})
    monkeypatch.setattr(dt, "MAX_DATA_ROWS", 100)                 # 120 rows: the same check as 10 M rows
    monkeypatch.setattr(np, "loadtxt", lambda *a, **k: pytest.fail("parsed before the row check"))
    assert "more than 100 data rows" in _identify_error(capsys, path)


@pytest.mark.parametrize("text", ["1_0", "\uff11", "\u0661", "0x1F", "inf", "-nan", "1e", "0b11", " 1 2"])
def test_csv_numbers_follow_the_decimal_grammar(text, good, tmp_path, capsys):
    t, q, qd, qdd, tau = good
    path = tmp_path / "bad.csv"
    _csv(path, t, {"q": q, "qd": qd, "qdd": qdd, "tau": tau})
    lines = path.read_text(encoding="utf-8").splitlines()
    cells = lines[5].split(",")
    cells[2] = text
    lines[5] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    msg = _identify_error(capsys, str(path))
    assert "line 6, column q_2" in msg


def test_no_inf_or_nan_in_the_identify_report(good, tmp_path, capsys):
    """Zero torques: every estimate is 0, so relative deviations are undefined -- said as n/a."""
    t, q, qd, qdd, tau = good
    path = _csv(tmp_path / "zero.csv", t, {"q": q, "qd": qd, "qdd": qdd, "tau": np.zeros_like(tau)})
    rc, out, err = run(capsys, "identify", "planar2r", path)
    assert rc == 0, err
    assert not NOT_FINITE.search(out + err), out
    assert "n/a" in out


def test_no_inf_in_the_excite_report(tmp_path, capsys):
    """One harmonic cannot excite planar2r's base parameters: cond is infinite, said in words."""
    rc, out, err = run(capsys, *EXCITE, "--harmonics", "1", "--period", "2", "--rate", "20",
                       "--out", str(tmp_path / "t.csv"))
    assert rc == 0, err
    assert not NOT_FINITE.search(out + err), out


# ------------------------------------------------------------------ manifests and MJCF


def test_a_deeply_nested_manifest_is_one_error(tmp_path, capsys):
    (tmp_path / ".symkin-manifest.json").write_text("[" * 200000 + "]" * 200000)
    (tmp_path / "eqs.md").write_text("mine\n")
    rc, out, err = run(capsys, "derive", "planar2r", "--fk", "--quiet", "--out", str(tmp_path / "eqs.md"))
    assert rc == 2 and "nested too deeply" in one_error(err)
    assert (tmp_path / "eqs.md").read_text() == "mine\n"


def test_mjcf_replicates_and_bodies_are_counted_before_mujoco_compiles(tmp_path, capsys, monkeypatch):
    mujoco = pytest.importorskip("mujoco")
    monkeypatch.setattr(mujoco.MjModel, "from_xml_path", lambda *a: pytest.fail("compiled before the count"))
    rep = tmp_path / "rep.xml"
    rep.write_text('<mujoco><worldbody><replicate count="20000" offset="0 0 0.1"><body><joint type="hinge"/>'
                   '<geom size="0.1"/></body></replicate></worldbody></mujoco>')
    assert len(rep.read_bytes()) < 303
    rc, out, err = run(capsys, "eval", str(rep), "M", "--q", "0")
    assert rc == 2 and "5000" in one_error(err)
    nested = tmp_path / "nested.xml"
    nested.write_text('<mujoco><worldbody><replicate count="100" offset="0 0 0.1"><replicate count="100" '
                      'offset="0.1 0 0"><body><geom size="0.1"/></body></replicate></replicate></worldbody></mujoco>')
    rc, out, err = run(capsys, "eval", str(nested), "M", "--q", "0")
    assert rc == 2 and "more than 5000 bodies" in one_error(err)
    flat = tmp_path / "flat.xml"
    flat.write_text("<mujoco><worldbody>" + '<body><geom size="0.1"/></body>' * 6000 + "</worldbody></mujoco>")
    rc, out, err = run(capsys, "eval", str(flat), "M", "--q", "0")
    assert rc == 2 and "more than 5000 bodies" in one_error(err)


def test_mjcf_include_errors_name_the_file_never_its_content(tmp_path, capsys):
    pytest.importorskip("mujoco")
    other = tmp_path / "private.xml"
    other.write_text('<secret_root_7f2c><child_name_9d1e value="x"/></secret_root_7f2c>')
    model = tmp_path / "m.xml"
    for ref in (str(other), "private.xml", "missing.xml"):
        model.write_text(f'<mujoco><include file="{ref}"/><worldbody><body><joint type="hinge"/>'
                         f'<geom size="0.1"/></body></worldbody></mujoco>')
        rc, out, err = run(capsys, "eval", str(model), "M", "--q", "0")
        msg = one_error(err)
        assert rc == 2 and ref in msg and "secret_root" not in err and "child_name" not in err, msg


def test_check_seed_is_bounded_and_named(capsys):
    rc, _, err = run(capsys, "check", "planar2r", "--seed", "-1")
    assert rc == 2 and "--seed" in one_error(err)
