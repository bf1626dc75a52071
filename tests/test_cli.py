"""The command line, called in-process (``main(argv)``) as users call it."""
import json
import math
import re

import numpy as np
import pytest

from helpers import run  # noqa: E402
from symkin.cli import main  # noqa: E402


def test_robots_lists_builtins(capsys):
    rc, out, _ = run(capsys, "robots")
    assert rc == 0
    rows = [line.split() for line in out.strip().splitlines()]
    assert ["planar2r", "dh", "2"] in rows


def test_eval_fk_json(capsys):
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", "0.1,0.2", "--json")
    assert rc == 0 and err == ""
    obj = json.loads(out)
    assert obj["robot"] == "planar2r" and obj["quantity"] == "fk"
    T = np.array(obj["value"])
    assert T.shape == (4, 4)
    # a1 = 1.0, a2 = 0.8 in the built-in spec
    assert T[0, 3] == pytest.approx(math.cos(0.1) + 0.8 * math.cos(0.3), abs=1e-12)


def test_eval_point_and_frames(capsys):
    rc, out, _ = run(capsys, "eval", "planar2r", "fk", "--q", "0,0", "--point", "0.2,0,0", "--json")
    assert rc == 0 and json.loads(out)["value"] == pytest.approx([2.0, 0.0, 0.0])
    for frame in ("base", "space", "body"):
        rc, out, _ = run(capsys, "eval", "planar2r", "jacobian", "--q", "0.3,0.5", "--frame", frame, "--json")
        assert rc == 0 and np.array(json.loads(out)["value"]).shape == (6, 2)
    # body z-rotation column is [0 0 0 0 0 1] for the last joint
    rc, out, _ = run(capsys, "eval", "planar2r", "jacobian", "--q", "0.3,0.5", "--frame", "body", "--json")
    J = np.array(json.loads(out)["value"])
    assert J[:, 1] == pytest.approx([0, 0.8, 0, 0, 0, 1])


def test_eval_text_output(capsys):
    rc, out, _ = run(capsys, "eval", "planar2r", "fk", "--q", "0,0")
    assert rc == 0 and "1.8" in out


@pytest.mark.parametrize("argv, message", [
    (["eval", "planar2r", "fk", "--q", "0.1"], "--q has 1 values; the robot has 2 joints"),
    (["eval", "planar2r", "fk", "--q", "a,b"], "--q: 'a' is not a number"),
    (["eval", "planar2r", "fk", "--q", "nan,0"], "not a finite number"),
    (["eval", "planar2r", "fk", "--q", "0,0", "--point", "1,2"], "--point has 2 values; a point is X,Y,Z"),
    (["eval", "planar2r", "speed", "--q", "0,0"], "unknown quantity 'speed'"),
    (["eval", "planar2r", "jacobian", "--q", "0,0", "--frame", "tool"], "invalid choice"),
    (["eval", "planar2r", "fk"], "required: --q"),
    (["eval", "planar2r", "fk", "--q", "0,0", "--param", "zz=1"], "--param: planar2r has no parameter 'zz'"),
    (["eval", "planar2r", "fk", "--q", "0,0", "--param", "a1"], "expected NAME=VALUE"),
    (["eval", "planar2r", "fk", "--q", "0,0", "--tip", "x"], "--tip chooses the model of a description file"),
    (["eval", "planar2r", "fk", "--q", "0,0", "--lock", "q1=0"], "--lock chooses the model of a description file"),
    (["eval", "planar2r", "fk", "--q", "0,0", "--lock", "q1"], "--lock 'q1': expected NAME=VALUE"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_is_one_error_line(capsys, argv, message):
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err


def test_a_misspelt_command_lists_every_command_and_help_lists_them_too(capsys):
    """The parser of a named command holds that subcommand alone (symkin.cli.build_parser); a word that
    is no command still gets the whole list, with the nearest one, and --help lists every command."""
    from symkin.cli import COMMANDS
    rc, out, err = run(capsys, "evl", "planar2r")
    assert rc == 2 and out == "" and err.count("\n") == 1
    assert "invalid choice: 'evl'" in err and "did you mean 'eval'?" in err
    assert all(f"'{name}'" in err for name in COMMANDS), err
    with pytest.raises(SystemExit):
        main(["--help"])
    listed = capsys.readouterr().out
    assert all(re.search(rf"^    {name} ", listed, re.M) for name in COMMANDS), listed


def test_param_changes_a_value(capsys):
    rc, out, _ = run(capsys, "eval", "planar2r", "fk", "--q", "0,0", "--param", "a2=2", "--json")
    assert rc == 0 and json.loads(out)["value"][0][3] == pytest.approx(3.0)


def _value(capsys, *argv):
    rc, out, err = run(capsys, "eval", *argv, "--json")
    assert rc == 0, err
    return np.array(json.loads(out)["value"], dtype=float)


def test_the_further_quantities_of_the_2r_arm(capsys):
    """Against closed forms (a1 = 1, a2 = 0.8) and against the contract's quantities."""
    q, qd, F = "0.3,0.5", "0.7,-0.4", "1.5,-2,0,0,0,0.25"
    qv, qdv, Fv = np.array([0.3, 0.5]), np.array([0.7, -0.4]), np.array([1.5, -2, 0, 0, 0, 0.25])
    det = _value(capsys, "planar2r", "jacobian_determinant", "--q", q)
    assert det == pytest.approx(1.0 * 0.8 * np.sin(0.5), rel=1e-12)                 # a1 a2 s_2
    assert _value(capsys, "planar2r", "manipulability", "--q", q) == pytest.approx(abs(det), rel=1e-12)
    J = _value(capsys, "planar2r", "jacobian", "--q", q)
    assert np.allclose(_value(capsys, "planar2r", "statics", "--q", q, "--wrench", F), J.T @ Fv, atol=1e-12)
    M = _value(capsys, "planar2r", "M", "--q", q)
    K = _value(capsys, "planar2r", "kinetic_energy", "--q", q, "--qd", qd)
    assert K == pytest.approx(0.5 * qdv @ M @ qdv, rel=1e-12)
    # dP/dq = g, by central differences
    h = 1e-6
    dP = [(_value(capsys, "planar2r", "potential_energy", "--q", ",".join(map(str, qv + h * e)))
           - _value(capsys, "planar2r", "potential_energy", "--q", ",".join(map(str, qv - h * e)))) / (2 * h)
          for e in np.eye(2)]
    assert np.allclose(dP, _value(capsys, "planar2r", "g", "--q", q), atol=1e-6)
    # J̇ = dJ/dt along qd, by central differences
    Jdot = _value(capsys, "planar2r", "jacobian_dot", "--q", q, "--qd", qd)
    Jp = _value(capsys, "planar2r", "jacobian", "--q", ",".join(map(str, qv + h * qdv)))
    Jm = _value(capsys, "planar2r", "jacobian", "--q", ",".join(map(str, qv - h * qdv)))
    assert np.allclose(Jdot, (Jp - Jm) / (2 * h), atol=1e-6)
    # friction = tau - tau without friction (puma560 has viscous and Coulomb friction)
    z, v = "0.1,-0.2,0.3,0,0.5,0", "1,-0.5,0.2,0,2,-1"
    fr = _value(capsys, "puma560", "friction", "--q", z, "--qd", v)
    full = _value(capsys, "puma560", "tau", "--q", z, "--qd", v, "--qdd", "0,0,0,0,0,0")
    rigid = _value(capsys, "puma560", "tau", "--q", z, "--qd", v, "--qdd", "0,0,0,0,0,0", "--no-friction")
    assert np.allclose(fr, full - rigid, atol=1e-9) and abs(fr[0]) > 1 and fr[3] == 0   # sign(0) = 0


@pytest.mark.parametrize("argv, message", [
    (["eval", "planar2r", "statics", "--q", "0,0"], "statics needs --wrench"),
    (["eval", "planar2r", "statics", "--q", "0,0", "--wrench", "1,2"], "--wrench has 2 values"),
    (["eval", "panda", "jacobian_determinant", "--q", "0,0,0,-1,0,1,0"], "6x7, not square; use manipulability"),
    (["eval", "planar2r", "kinetic_energy", "--q", "0,0"], "kinetic_energy needs --qd"),
])
def test_further_quantities_check_their_inputs(capsys, argv, message):
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == "" and err.startswith("error: ") and message in err, err


def test_python_dash_m(tmp_path):
    import subprocess
    import sys
    p = subprocess.run([sys.executable, "-m", "symkin", "eval", "planar2r", "fk", "--q", "0,0", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and json.loads(p.stdout)["value"][0][3] == pytest.approx(1.8)
    p = subprocess.run([sys.executable, "-m", "symkin", "eval", "/nonexistent/robot.yaml", "fk", "--q", "0"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stderr.startswith("error:") and "Traceback" not in p.stderr


def test_negative_values_after_options(capsys):
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", "-1.0,0.5", "--json")
    assert rc == 0, err
    assert json.loads(out)["value"][0][3] == pytest.approx(math.cos(-1.0) + 0.8 * math.cos(-0.5))
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", "-.5,-0.5", "--point", "-1,0,0", "--json")
    assert rc == 0, err


def test_one_joint_jacobian_is_6x1(tmp_path, capsys):
    spec = tmp_path / "one.yaml"
    spec.write_text("name: one\nconvention: dh\njoints:\n  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0}\n")
    rc, out, _ = run(capsys, "eval", str(spec), "jacobian", "--q", "0.2", "--json")
    assert rc == 0 and np.array(json.loads(out)["value"]).shape == (6, 1)
