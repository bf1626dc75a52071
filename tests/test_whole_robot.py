"""The whole robot of a description file (issue 9) against Pinocchio on example-robot-data's files.

Every comparison is against Pinocchio's full model of the same URDF (``buildModelFromXML``: every
body) reduced with ``buildReducedModel`` at the same locks (``robot_data.reduced_pinocchio_model``,
written independently of symkin), or built with ``mimic=True``: ``M, g, C qd, tau, qdd`` and the
pose and three Jacobians of every tip, at seeded random states, to 1e-9 relative to max(1, |ref|)
(both sides compute in doubles from the same decimals: ~1e-14 observed). On the trees
``symkin.check_model`` also holds (Ṁ − 2C skew, energy balance, J vs finite differences, ...).
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

import robot_data
import symkin
from symkin.cli import main

pin = pytest.importorskip("pinocchio")

REL = 1e-9
PANDA = "panda_description/urdf/panda.urdf"


@functools.lru_cache(maxsize=None)
def _text(rel):
    return robot_data.urdf(rel).read_text(encoding="utf-8")


def _compare(rel, tip=None, lock=None, base=None, frames=None, seed=7):
    robot = symkin.load(str(robot_data.urdf(rel)), base=base, tip=tip, lock=lock)
    model = robot_data.reduced_pinocchio_model(_text(rel), base, robot.tips, lock)
    err = robot_data.pinocchio_errors(robot, model, seed=seed, frames=frames)
    assert max(err.values()) < REL, err
    return robot


@pytest.mark.parametrize("rel, tip, lock, n", [
    (PANDA, "panda_link8", None, 7),
    (PANDA, "panda_link8", {"panda_finger_joint1": 0.04}, 7),
    (PANDA, "panda_hand_tcp", {"panda_finger_joint1": 0.013}, 7),
    ("so_arm_description/urdf/so100.urdf", "gripper", {"gripper": 0.0}, 5),
    ("so_arm_description/urdf/so100.urdf", "gripper", {"gripper": 0.5}, 5),
    ("so_arm_description/urdf/so101.urdf", "gripper_frame_link", {"gripper": 0.0}, 5),
    ("so_arm_description/urdf/so101.urdf", "gripper_frame_link", {"gripper": 0.5}, 5),
    ("z1_description/urdf/z1.urdf", "link06", None, 6),
    ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", None, 6),
], ids=["panda", "panda-open", "panda-tcp", "so100-0", "so100-0.5", "so101-0", "so101-0.5", "z1", "kinova"])
def test_arms_with_their_grippers_equal_the_reduced_full_model(rel, tip, lock, n):
    robot = _compare(rel, tip, lock)
    assert robot.n == n


def test_the_panda_hand_moves_the_dynamics():
    """The hand counts: g of the flange-tipped Panda differs from the bare arm's by the hand's weight."""
    path = str(robot_data.urdf(PANDA))
    whole, bare = symkin.load(path, tip="panda_link8"), symkin.load(path, tip="panda_link8", drop_below_tip=True)
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.3, 1.7, 0.4])
    assert np.abs(whole.numeric("g")(q) - bare.numeric("g")(q)).max() > 0.5
    assert float(whole.joints[-1].link.mass) == pytest.approx(0.735522 + 0.73 + 2 * 0.015, abs=1e-12)
    assert any("drop-below-tip" in note for note in bare.notes)
    assert not any("drop-below-tip" in note for note in whole.notes)


@pytest.mark.parametrize("rel, tip, n, tips", [
    ("allegro_hand_description/urdf/allegro_right_hand.urdf", None, 16,
     ["link_3.0_tip", "link_15.0_tip", "link_7.0_tip", "link_11.0_tip"]),
    ("baxter_description/urdf/baxter.urdf", "left_gripper,right_gripper", 14, ["left_gripper", "right_gripper"]),
    ("double_pendulum_description/urdf/double_pendulum.urdf", None, 2, ["link2"]),
], ids=["allegro", "baxter", "double_pendulum"])
def test_trees_equal_pinocchio_and_pass_the_checks(rel, tip, n, tips):
    robot = _compare(rel, tip)
    assert robot.n == n and robot.tips == tips
    # the joint order is Pinocchio's (children by joint name, depth first)
    model = robot_data.reduced_pinocchio_model(_text(rel), None, robot.tips)
    assert robot.joint_names == list(model.names)[1:]
    report = symkin.check_model(robot, samples=3)
    assert report.passed, [c for c in report.checks if not c.passed]


def test_baxter_locks_its_head_and_grippers():
    robot = symkin.load(str(robot_data.urdf("baxter_description/urdf/baxter.urdf")),
                        tip="left_gripper,right_gripper")
    notes = " ".join(robot.notes)
    assert "head_pan = 0" in notes and "l_gripper_r_finger_joint = 0" in notes


def test_every_link_is_a_frame_of_the_model():
    """``--link`` reaches any URDF link: the allegro's knuckles against Pinocchio's body frames."""
    rel = "allegro_hand_description/urdf/allegro_right_hand.urdf"
    robot = symkin.load(str(robot_data.urdf(rel)))
    links = [l.get("name") for l in __import__("xml.etree.ElementTree").etree.ElementTree.fromstring(
        _text(rel)).findall("link")]
    assert sorted(robot.link_names) == sorted(links)
    model = robot_data.reduced_pinocchio_model(_text(rel), None, robot.tips)
    err = robot_data.pinocchio_errors(robot, model, seed=3, states=2, frames=["link_1.0", "link_14.0", "palm_link"])
    assert err["fk"] < REL and err["J_base"] < REL


# ------------------------------------------------------------------ mimic joints


MIMIC_URDF = """<?xml version="1.0"?>
<robot name="mimic_arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0.05" rpy="0.1 0.2 0.3"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0.01 0"/><mass value="1.2"/>
    <inertia ixx="0.004" ixy="0" ixz="0.0003" iyy="0.01" iyz="0" izz="0.011"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0 0.05 0.02"/><mass value="0.7"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.001"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.03 0 0"/><mass value="0.3"/>
    <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial></link>
  <link name="tool"/>
  <joint name="a1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="a2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.2 0 0.1" rpy="1.2 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="a3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0" rpy="0 0.3 0"/>
    <axis xyz="0 0.6 0.8"/><limit lower="-3" upper="3" effort="10" velocity="2"/>
    <mimic joint="a2" multiplier="-0.7" offset="0.25"/></joint>
  <joint name="a4" type="prismatic"><parent link="l3"/><child link="l4"/><origin xyz="0 0.2 0"/>
    <axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="10" velocity="2"/></joint>
  <joint name="flange" type="fixed"><parent link="l4"/><child link="tool"/><origin xyz="0.05 0 0" rpy="0 0 0.5"/></joint>
</robot>
"""


def test_a_mimic_joint_on_the_chain_equals_pinocchio_mimic(tmp_path):
    path = tmp_path / "mimic_arm.urdf"
    path.write_text(MIMIC_URDF)
    robot = symkin.load(str(path))
    assert robot.joint_names == ["a1", "a2", "a4"] and robot.joints[2].mimic is not None
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    err = robot_data.pinocchio_errors(robot, model, seed=11)
    assert max(err.values()) < REL, err


def test_the_panda_fingers_as_mimic_joints_equal_pinocchio_mimic():
    """A real mimic joint on a chain: the Panda to both fingers, panda_finger_joint2 following joint1."""
    path = str(robot_data.urdf(PANDA))
    robot = symkin.load(path, tip="panda_leftfinger,panda_rightfinger,panda_hand_tcp")
    assert robot.n == 8 and robot.joint_names[-1] == "panda_finger_joint1"
    model = pin.buildModelFromUrdf(path, mimic=True)
    err = robot_data.pinocchio_errors(robot, model, seed=5)
    assert max(err.values()) < REL, err


# ------------------------------------------------------------------ bad input: one line, exit 2


def _one_error(capsys, argv, words):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("warning:")]
    assert out == "" and len(lines) == 1 and lines[0].startswith("error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_bad_model_options_are_one_error_line(tmp_path, capsys):
    panda = str(robot_data.urdf(PANDA))
    q7 = ["--q", "0,0,0,-1,0,1,0"]
    _one_error(capsys, ["eval", panda, "g", *q7, "--tip", "panda_link8", "--lock", "nope=0"], ["--lock nope", "no joint"])
    _one_error(capsys, ["eval", panda, "g", *q7, "--tip", "panda_link8", "--lock", "panda_finger_joint1=0.08"],
               ["outside the joint's limits [0, 0.04]"])
    _one_error(capsys, ["eval", panda, "g", *q7, "--tip", "panda_link8", "--lock", "panda_finger_joint2=0.01"],
               ["mimics", "lock 'panda_finger_joint1' instead"])
    _one_error(capsys, ["eval", panda, "g", *q7, "--base", "panda_link5", "--tip", "panda_link3"], ["not below"])
    _one_error(capsys, ["eval", panda, "g", *q7, "--lock", "panda_joint1"], ["expected NAME=VALUE"])
    cycle = tmp_path / "cycle.urdf"
    cycle.write_text(MIMIC_URDF.replace('<axis xyz="0 1 0"/><limit', '<axis xyz="0 1 0"/><mimic joint="a3"/><limit'))
    _one_error(capsys, ["eval", str(cycle), "M", "--q", "0"], ["cycle", "a2 -> a3 -> a2"])


def test_a_locked_mimic_master_locks_its_mimic_joints_too():
    """Decision: ``--lock`` on a master locks both; on the Panda with the fingers on the model's
    chains, locking finger 1 at 0.02 puts finger 2 at 0.02 too (and neither is a coordinate)."""
    robot = symkin.load(str(robot_data.urdf(PANDA)), tip="panda_leftfinger,panda_rightfinger",
                        lock={"panda_finger_joint1": 0.02})
    assert robot.n == 7
    notes = " ".join(robot.notes)
    assert "panda_finger_joint1 = 0.02" in notes and "panda_finger_joint2 = 0.02" in notes
    model = robot_data.reduced_pinocchio_model(_text(PANDA), None, ["panda_link8"], {"panda_finger_joint1": 0.02})
    err = robot_data.pinocchio_errors(robot, model, seed=2, frames=[])
    assert max(err.values()) < REL, err


# ------------------------------------------------------------------ xacro


XACRO = """<?xml version="1.0"?>
<robot name="xarm2" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="length" default="0.5"/>
  <xacro:property name="L" value="$(arg length)"/>
  <xacro:macro name="segment" params="i parent">
    <link name="l${i}"><inertial><origin xyz="${L/2} 0 0"/><mass value="1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="${L*L/12}" iyz="0" izz="${L*L/12}"/></inertial></link>
    <joint name="j${i}" type="revolute"><parent link="${parent}"/><child link="l${i}"/>
      <origin xyz="${(i - 1) * L} 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  </xacro:macro>
  <link name="base"/>
  <xacro:segment i="1" parent="base"/>
  <xacro:segment i="2" parent="l1"/>
</robot>
"""


def test_xacro_files_go_through_xacro(tmp_path, capsys):
    pytest.importorskip("xacro")
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(XACRO)
    r = symkin.load(str(path))
    assert r.joint_names == ["j1", "j2"]
    assert np.allclose(r.numeric("fk")([0, 0])[:3, 3], [0.5, 0, 0])
    r = symkin.load(str(path), xacro_args={"length": "0.8"})
    assert np.allclose(r.numeric("fk")([0, 0])[:3, 3], [0.8, 0, 0])
    assert main(["eval", str(path), "fk", "--q", "0,0", "--xacro-arg", "length=0.3", "--json"]) == 0
    assert '"value"' in capsys.readouterr().out
    bad = tmp_path / "bad.xacro"
    bad.write_text(XACRO.replace("$(arg length)", "$(arg nowhere)"))
    _one_error(capsys, ["eval", str(bad), "fk", "--q", "0,0"], ["xacro failed", "nowhere"])


def test_a_xacro_without_the_extra_installed_says_how(tmp_path, monkeypatch, capsys):
    import sys
    path = tmp_path / "arm.xacro"
    path.write_text(XACRO)
    monkeypatch.setitem(sys.modules, "xacro", None)
    _one_error(capsys, ["eval", str(path), "fk", "--q", "0,0"], ["pip install 'symkin[xacro]'"])


# ------------------------------------------------------------------ derive and draw of a tree


FORK = """<?xml version="1.0"?>
<robot name="fork">
  <link name="base"/>
  <link name="torso"><inertial><mass value="3"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.05"/></inertial></link>
  <link name="left"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="right"><inertial><origin xyz="0 0.2 0"/><mass value="1.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
  <link name="hand"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="waist" type="revolute"><parent link="base"/><child link="torso"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
  <joint name="shoulder_l" type="revolute"><parent link="torso"/><child link="left"/><origin xyz="0 0.2 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
  <joint name="shoulder_r" type="revolute"><parent link="torso"/><child link="right"/><origin xyz="0 -0.2 0.3"/>
    <axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
  <joint name="wrist" type="fixed"><parent link="left"/><child link="hand"/><origin xyz="0.4 0 0"/></joint>
</robot>
"""


def test_derive_of_a_tree_prints_every_branch_and_the_decisions(tmp_path, capsys):
    path = tmp_path / "fork.urdf"
    path.write_text(FORK)
    assert main(["derive", str(path), "--fk", "--jacobian"]) == 0
    out = capsys.readouterr().out
    assert "A tree with 2 tool frames: hand, right" in out
    assert "The pose of hand in the base frame:" in out and "The pose of right in the base frame:" in out
    assert "A_1 A_2 T_hand" in out
    assert "The Jacobian of right" in out
    assert main(["derive", str(path), "--fk", "--tip", "left", "--drop-below-tip"]) == 0
    assert "--drop-below-tip: the 1 link(s) below the tips are left out" in capsys.readouterr().out
    assert main(["derive", str(path), "--fk", "--tip", "hand"]) == 0
    assert "Locked at 0 (clipped into the limits), off the chains to the tips: shoulder_r = 0." in \
        capsys.readouterr().out


def test_draw_of_a_tree(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from symkin.drawing import tree_geometry
    path = tmp_path / "fork.urdf"
    path.write_text(FORK)
    robot = symkin.load(str(path))
    q = [0.3, -0.4, 0.5]
    poses, segments, tips = tree_geometry(robot, q)
    assert segments == [(0, 1), (1, 2), (1, 3), (2, 4), (3, 5)] and tips == [4, 5]
    for k, tip in zip(tips, robot.tips):
        assert np.abs(poses[k] - robot.numeric("fk", link=tip)(q)).max() < 1e-12
    png = tmp_path / "fork.png"
    assert main(["draw", str(path), "--q", "0.3,-0.4,0.5", "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "wrote" in capsys.readouterr().err
    _one_error(capsys, ["draw", str(path), "--q", "0.3,-0.4,0.5", "--out", str(png), "--ellipsoid"],
               ["single tool frame"])
