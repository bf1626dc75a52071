"""``symkin derive`` of robots with ``<mimic>`` joints (issue 24: every such URDF was an internal
``IndexError`` in the notation, which named one symbol per joint instead of one per coordinate).

Oracles: a two-link arm whose second joint mimics the first (``q2 = 0.5 q1 + 0.1``), with M worked
out by hand, and example-robot-data's Panda hand, whose second finger mimics the first: its mass
matrix is the sum of the two finger masses the file gives (both fingers slide with q).
"""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest
import sympy as sp

import robot_data
from helpers import run

LINK = ('<link name="{}"><inertial><mass value="1"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')
LIM = '<limit lower="-2" upper="2" effort="5" velocity="1"/>'
ARM = ('<robot name="fork">' + LINK.format("base") + LINK.format("l1") + LINK.format("l2")
       + '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.5"/>'
       + '<axis xyz="0 0 1"/>' + LIM + '</joint>'
       + '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>'
       + '<axis xyz="0 0 1"/>' + LIM + '<mimic joint="j1" multiplier="0.5" offset="0.1"/></joint></robot>')


def test_derive_of_a_mimic_chain(capsys, tmp_path):
    path = tmp_path / "fork.urdf"
    path.write_text(ARM)
    rc, out, err = run(capsys, "derive", str(path))
    assert rc == 0, err
    assert "1 joints" in out and "Joint j2 follows j1 (mimic): j2 = 0.5 j_1 + 0.1" in out
    assert "T_0^2 = A_1 A_2" in out           # two transforms: the pose is through the mimic joint's A_2
    rc, out, err = run(capsys, "derive", str(path), "--format", "json")
    assert rc == 0, err
    M = sp.Matrix(json.loads(out)["quantities"]["M"]).applyfunc(sp.sympify)
    # about the j1 axis: izz of l1 + izz of l2 (l2 turns at q1' + q2' = 1.5 q1') + m2 0.3^2 (its COM is
    # 0.3 from the j1 axis)
    assert float(M[0, 0]) == pytest.approx(0.01 + 0.01 * 1.5 ** 2 + 1 * 0.3 ** 2, abs=1e-12)


def test_derive_of_the_panda_hand(capsys):
    path = robot_data.urdf("panda_description/urdf/panda.urdf")
    rc, out, err = run(capsys, "derive", str(path), "--base", "panda_hand", "--format", "json")
    assert rc == 0, err
    data = json.loads(out)
    M = sp.Matrix(data["quantities"]["M"]).applyfunc(sp.sympify)
    root = ET.parse(path).getroot()
    mass = {l.get("name"): float(l.find("inertial/mass").get("value")) for l in root.findall("link")
            if l.find("inertial") is not None}
    assert M.shape == (1, 1)
    assert float(M[0, 0]) == pytest.approx(mass["panda_leftfinger"] + mass["panda_rightfinger"], rel=1e-12)
    rc, out, err = run(capsys, "derive", str(path), "--base", "panda_hand", "--fk")
    assert rc == 0 and "follows panda_finger_joint1 (mimic)" in out, err
