"""``symkin robots --details``: each stated difference from a well-known model holds numerically, at
seeded random joint values (1e-9 m / rad), against that model itself -- the Robotics Toolbox for
Python when installed, example-robot-data's URDFs."""
from __future__ import annotations

import json

import numpy as np
import pytest

import symkin
from symkin.cli import main
from symkin.robots import notes
from tests.robot_data import urdf

TOL = 1e-9


def Rz(a):
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def Tz(d):
    T = np.eye(4)
    T[2, 3] = d
    return T


def configurations(robot, k=4, seed=0):
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.lower, -np.pi)
    hi = np.minimum(robot.upper, np.pi)
    return [rng.uniform(lo, hi) for _ in range(k)]


def test_details_lists_every_builtin_with_its_notes(capsys):
    assert main(["robots", "--details", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(rows) == set(symkin.builtin_names())
    for name, diffs in notes.DIFFERENCES.items():
        assert rows[name]["differences"] == diffs
    assert main(["robots", "--details"]) == 0
    text = capsys.readouterr().out
    assert "0.67183" in text and "Tz(0.103) * Rz(-pi/4)" in text and "Rz(pi)" in text


def test_ur5_frame_0_is_the_urdf_base_link_turned_by_pi():
    r = symkin.load("ur5")
    u = symkin.load(str(urdf("ur_description/urdf/ur5_robot.urdf")), tip="tool0")
    assert u.joint_names[0] == "shoulder_pan_joint" and u.n == 6
    for q in configurations(r):
        assert np.abs(u.numeric("fk")(q) - Rz(np.pi) @ r.numeric("fk")(q)).max() < 1e-10


def test_panda_tool_is_the_flange_and_the_hand_is_turned_by_minus_pi_over_4():
    r = symkin.load("panda")
    hand = symkin.load(str(urdf("panda_description/urdf/panda.urdf")), tip="panda_hand")
    for q in configurations(r):
        assert np.abs(hand.numeric("fk")(q) - r.numeric("fk")(q) @ Rz(-np.pi / 4)).max() < 1e-10


def test_against_the_robotics_toolbox():
    rtb = pytest.importorskip("roboticstoolbox")
    puma, p = symkin.load("puma560"), rtb.models.DH.Puma560()
    for q in configurations(puma):
        assert np.abs(p.fkine(q).A - Tz(0.67183) @ puma.numeric("fk")(q)).max() < TOL
    panda, pa = symkin.load("panda"), rtb.models.DH.Panda()
    for q in configurations(panda):
        assert np.abs(pa.fkine(q).A - panda.numeric("fk")(q) @ Tz(0.103) @ Rz(-np.pi / 4)).max() < TOL
