"""IK inputs: every numeric option finite and in range (one error), JSON always valid, and what the
solver libraries print kept off the user's output."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import symkin
from symkin.inverse_kinematics.messages import captured_output
from helpers import run  # noqa: E402

CONTRACT_KEYS = {"robot", "success", "q", "position_error", "rotation_error", "iterations", "time_s"}


@pytest.fixture(scope="module")
def ur5():
    return symkin.load("ur5")


def reachable(robot, seed=0):
    q = np.random.default_rng(seed).uniform(-1.5, 1.5, robot.n)
    return np.array(robot.numeric("fk")(q)), q


@pytest.mark.parametrize("options, message", [
    (dict(method="dls", damping=-1.0), "damping"), (dict(method="dls", damping=0.0), "damping"),
    (dict(method="dls", damping=math.nan), "damping"), (dict(regularization=math.nan), "regularization"),
    (dict(regularization=-1e-3), "regularization"), (dict(regularization=math.inf), "regularization"),
    (dict(tolerance=math.inf), "tolerance"), (dict(tolerance=-1), "tolerance"),
    (dict(time_budget=math.nan), "time_budget"), (dict(max_attempts=0), "max_attempts"),
    (dict(max_iterations=2.5), "max_iterations"), (dict(max_attempts=True), "max_attempts"),
])
def test_numeric_options_are_validated(ur5, options, message):
    T, _ = reachable(ur5)
    with pytest.raises(ValueError, match=message):
        symkin.ik(ur5, T, **options)


@pytest.mark.parametrize("x", [1e300, 1e7, -2e6])
def test_a_target_beyond_any_reach_is_refused(ur5, x):
    T = np.eye(4)
    T[0, 3] = x
    with pytest.raises(ValueError, match="more than 1e\\+06 m"):
        symkin.ik(ur5, T)


@pytest.mark.parametrize("argv, option", [
    (["--pose", "1e300,0,0,0,0,0"], "more than 1e+06 m"), (["--tolerance", "nan"], "--tolerance"),
    (["--tolerance", "0"], "--tolerance"), (["--time-budget", "inf"], "--time-budget"),
    (["--time-budget", "1e9"], "--time-budget"), (["--seed", "-1"], "--seed"),
])
def test_cli_options_are_one_error(capsys, argv, option):
    base = ["ik", "ur5", "--pose", "0.3,0.2,0.4,0,3.14,0", "--json"]
    if argv[0] == "--pose":
        base = ["ik", "ur5", "--json"]
    rc, out, err = run(capsys, *base, *argv)
    assert rc == 2 and out == "" and err.startswith("error: ") and err.count("\n") == 1 and option in err, err


@pytest.mark.parametrize("method", ["transpose", "pinv", "dls", "auto"])
def test_json_follows_the_contract_whatever_the_outcome(capsys, ur5, method):
    _, q = reachable(ur5, 3)
    rc, out, err = run(capsys, "ik", "ur5", "--target-q", ",".join(map(str, q)), "--method", method, "--json",
                       "--time-budget", "0.05")
    assert rc in (0, 1), err
    obj = json.loads(out)           # strict: Infinity or NaN would not parse with parse_constant
    json.loads(out, parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
    assert CONTRACT_KEYS <= set(obj) and obj["success"] is (rc == 0)
    assert len(obj["q"]) == 6 and all(math.isfinite(v) for v in obj["q"])
    assert err == ""


def test_solver_library_output_is_collected_not_printed(capsys):
    """CasADi's warnings (here: IPOPT meeting NaN) go through sys.stderr; they are collected."""
    import casadi as ca
    x = ca.SX.sym("x")
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": ca.log(x) ** 2},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    lines = []
    with captured_output(lines):
        solver(x0=-1)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    assert lines and all("NaN detected" in line for line in lines)


def test_ik_cli_keeps_library_messages_to_one_summary_line(capsys, monkeypatch):
    from symkin.inverse_kinematics import nlp

    real = nlp.solve_nlp

    def noisy(*args, **kw):
        import sys
        for k in range(179):
            print(f'CasADi - WARNING("ur5_ik_nlp:nlp_f failed: Inf detected ({k})")', file=sys.stderr)
        print("IPOPT says hello", file=sys.stdout)
        return real(*args, **kw)

    monkeypatch.setattr(nlp, "solve_nlp", noisy)
    argv = ["ik", "ur5", "--pose", "3,0,0,0,0,0", "--method", "ipopt", "--json", "--time-budget", "0.05"]
    rc, out, err = run(capsys, *argv)
    assert rc == 1
    obj = json.loads(out)
    assert CONTRACT_KEYS <= set(obj)
    assert err.count("\n") == 1 and err.startswith("warning: the solver libraries reported"), err
    count = int(err.split("reported ")[1].split()[0])
    assert count >= 180 and count % 180 == 0      # 179 warnings and one line of stdout per IPOPT call
    rc, out, err = run(capsys, *argv, "--verbose")
    json.loads(out)
    lines = err.splitlines()
    assert len(lines) >= 180 and all(line.startswith("solver: ") for line in lines)
