"""``symkin check``: the identities hold for correct models and catch broken ones.

A check that cannot fail is worth nothing, so each one is also run on a model broken on purpose
(a Coriolis matrix scaled by 1/2, a Jacobian scaled by 1.01, an arm whose last joint moves nothing).
"""
from __future__ import annotations

import dataclasses

import json

import casadi as ca
import pytest

import symkin
from symkin import functions
from symkin.checks import check_model
from symkin.cli import main
from symkin.io import builtin_names
from robot_data import urdf


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("name", sorted(builtin_names()))
def test_every_builtin_passes(capsys, name):
    rc, out, err = run(capsys, "check", name, "--samples", "5")
    assert rc == 0, out + err
    assert "all 11 checks passed" in out


def test_a_urdf_arm_passes_and_json_lists_every_check(capsys):
    rc, out, _ = run(capsys, "check", str(urdf("ur_description/urdf/ur5_robot.urdf")), "--tip", "tool0",
                     "--samples", "5", "--json")
    report = json.loads(out)
    assert rc == 0 and report["passed"] and report["robot"] == "ur5" and len(report["checks"]) == 11
    assert all(c["value"] <= c["bound"] for c in report["checks"] if c["relation"] == "<=")


ARM = """name: arm
convention: dh
joints:
  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0, LINK1}
  - {name: q2, type: revolute, a: 1, alpha: 0, d: 0, theta: 0, LINK2}
"""
ROD = "link: {mass: 1, com: [-0.5, 0, 0], inertia: [0, 0.08, 0.08, 0, 0, 0]}"


def _spec(tmp_path, link1, link2):
    path = tmp_path / "arm.yaml"
    path.write_text(ARM.replace(", LINK1", link1).replace(", LINK2", link2))
    return str(path)


def test_a_massless_arm_gets_the_kinematics_checks_only(tmp_path, capsys):
    rc, out, _ = run(capsys, "check", _spec(tmp_path, "", ""))
    assert rc == 0 and "all 4 checks passed" in out and "dynamics checks do not apply" in out


def test_a_joint_that_moves_nothing_makes_M_singular(tmp_path, capsys):
    """The second link is a point mass on the second joint's axis: M is singular, forward dynamics undefined."""
    spec = _spec(tmp_path, ", " + ROD, ", link: {mass: 1, com: [-1, 0, 0]}")
    rc, out, _ = run(capsys, "check", spec)
    assert rc == 1 and "checks FAILED" in out
    line = next(l for l in out.splitlines() if "positive definite" in l)
    assert "FAILED" in line and "moves no mass" in line
    assert "along joint q2:" in line                    # the joint whose link is the point on its axis
    for ok in ("R Rᵀ", "M = Mᵀ", "Ṁ − 2C", "Euler–Lagrange"):     # what does not need M⁻¹ still holds
        assert next(l for l in out.splitlines() if ok in l).endswith("ok")
    rc, out, _ = run(capsys, "check", _spec(tmp_path, ", " + ROD, ", " + ROD))
    assert rc == 0


def _broken(monkeypatch, quantity, factor):
    original = functions.QUANTITIES[quantity].build

    def broken(robot, chain, s, **opts):
        f = original(robot, chain, s, **opts)
        args = [ca.SX.sym(f.name_in(i), f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
        return ca.Function(f.name(), args, [factor * f(*args)], f.name_in(), f.name_out())
    monkeypatch.setitem(functions.QUANTITIES, quantity, dataclasses.replace(functions.QUANTITIES[quantity], build=broken))


def test_a_wrong_coriolis_matrix_is_caught(monkeypatch):
    _broken(monkeypatch, "C", 0.5)
    report = check_model(symkin.load("puma560"), samples=5)
    failed = {c.name for c in report.checks if not c.passed}
    assert failed == {"Ṁ − 2C skew-symmetric", "C q̇ = τ(q, q̇, 0) − g"}


def test_a_wrong_jacobian_is_caught(monkeypatch):
    _broken(monkeypatch, "jacobian", 1.01)
    report = check_model(symkin.load("ur5"), samples=5)
    failed = {c.name for c in report.checks if not c.passed}
    assert "J q̇ = d/dt FK (central difference)" in failed and not report.passed


def test_a_wrong_jacobian_derivative_is_caught(monkeypatch):
    _broken(monkeypatch, "jacobian_dot", 1.01)
    report = check_model(symkin.load("stanford"), samples=5)
    assert {c.name for c in report.checks if not c.passed} == {"J̇ = d/dt J (central difference)"}


def test_free_parameters_need_values(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_text(ARM.replace("a: 1", "a: L").replace("joints:", "parameters: {L: null}\njoints:")
                    .replace(", LINK1", ", " + ROD).replace(", LINK2", ", " + ROD))
    rc, _, err = run(capsys, "check", str(path))
    assert rc == 2 and err.startswith("error: ") and "(L)" in err and "--param" in err
    rc, out, _ = run(capsys, "check", str(path), "--param", "L=0.7")
    assert rc == 0 and "all 11 checks passed" in out


@pytest.mark.parametrize("argv, words", [
    (["check", "planar2r", "--samples", "0"], "--samples"),
    (["check", "planar2r", "--samples", "x"], "invalid int"),
    (["check", "no_such_robot"], "unknown robot"),
])
def test_bad_input_is_one_error_line(capsys, argv, words):
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == "" and err.startswith("error: ") and err.count("\n") == 1 and words in err, err


def _hopper(tmp_path):
    from helpers import HOPPER
    path = tmp_path / "hopper.yaml"
    path.write_text(HOPPER)
    return symkin.load(str(path))


def test_a_floating_base_passes_and_its_broken_coriolis_is_caught(tmp_path, monkeypatch):
    """A free-flyer robot (nq = 9, nv = 8): the finite differences move q along the group (integrate), Ṁ and
    the energy's rate take q̇ of the quaternion from the angular velocity; the Lagrange check is skipped
    (it differentiates in q). It was an error ('operands could not be broadcast together with shapes (9,)
    (8,)'). A Coriolis matrix scaled by 1/2 still fails the two checks it breaks."""
    robot = _hopper(tmp_path)
    report = check_model(robot, samples=4)
    assert report.passed, [(c.name, c.value) for c in report.checks if not c.passed]
    skipped = {c.id for c in report.checks if c.skipped}
    assert skipped == {"lagrange_newton_euler"} and len(report.checks) == 11
    _broken(monkeypatch, "C", 0.5)
    report = check_model(_hopper(tmp_path), samples=4)
    assert {c.id for c in report.checks if not c.passed} == {"mdot_2c_skew", "coriolis_velocity"}
