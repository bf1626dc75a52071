"""Forward kinematics, the three Jacobians and the URDF mass properties against Pinocchio.

For every serial arm of example-robot-data (``robot_data.ARMS``) and for a synthetic URDF
that exercises what the real ones do not (fixed links with inertials between moving
joints, side bodies, unaligned and non-unit axes, prismatic and continuous joints),
symkin's CasADi functions are compared with Pinocchio at seeded random configurations
within the joint limits.

The Pinocchio model is the full model of the URDF reduced with the joints off the chain locked
(``robot_data.reduced_pinocchio_model``): the bodies below the tip (the Panda's hand and fingers,
the z1 gripper) belong to the last moving link in both, so the inertias must agree too.

Frame correspondences (CONTRACT section 1):

* ``base``  <-> ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)``;
* ``body``  <-> ``computeFrameJacobian(..., LOCAL)``;
* ``space`` <-> ``getFrameJacobian(..., WORLD)`` after ``computeJointJacobians``: for a frame,
  Pinocchio's WORLD Jacobian is the spatial twist of the frame's body at the world origin,
  i.e. J_s, the same for every frame fixed on the same joint.

Tolerance 1e-9: both sides evaluate the same products of rotations in double precision;
the errors measured are ~1e-15 (a few ulps of the ~1 m lever arms).
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

import robot_data
from symkin.io.urdf import load_urdf_text

pin = pytest.importorskip("pinocchio")

TOL = 1e-9
N_CONFIGS = 5


@functools.lru_cache(maxsize=None)
def setup(text: str, base, tip):
    """symkin robot, its CasADi functions, Pinocchio model/data and the tip frame id."""
    robot = load_urdf_text(text, origin="<test>", base=base, tip=tip)
    model = robot_data.reduced_pinocchio_model(text, base, robot.tips)
    funcs = {"fk": robot.function("fk")}
    for f in ("base", "space", "body"):
        funcs[f] = robot.function("jacobian", frame=f)
    fid = model.getFrameId(robot.tip_link)
    assert fid < model.nframes, robot.tip_link
    return robot, funcs, model, fid


def pinocchio_q(robot, model, q):
    """Pinocchio's configuration for symkin's ``q`` and the velocity columns of symkin's joints.

    A continuous joint is a unit-circle joint in Pinocchio (``RUB*``: nq = 2, (cos, sin)).
    """
    qp = pin.neutral(model)
    cols = []
    for i, j in enumerate(robot.joints):
        jid = model.getJointId(j.name)
        assert jid < model.njoints, j.name
        jm = model.joints[jid]
        if jm.nq == 2:
            assert jm.shortname().startswith("JointModelRUB"), jm.shortname()
            qp[jm.idx_q:jm.idx_q + 2] = [np.cos(q[i]), np.sin(q[i])]
        else:
            qp[jm.idx_q] = q[i]
        cols.append(jm.idx_v)
    return qp, cols


def random_configurations(robot, seed, count=N_CONFIGS):
    rng = np.random.default_rng(seed)
    lo = np.maximum(np.array(robot.lower), -np.pi)
    hi = np.minimum(np.array(robot.upper), np.pi)
    return [rng.uniform(lo, hi) for _ in range(count)]


def compare(text, base, tip, seed):
    """Max abs differences symkin - Pinocchio: fk, base, space, body."""
    robot, funcs, model, fid = setup(text, base, tip)
    assert model.nv == robot.n           # the truncated model has exactly symkin's joints
    data = model.createData()
    err = dict.fromkeys(("fk", "base", "space", "body"), 0.0)
    for q in random_configurations(robot, seed):
        qp, cols = pinocchio_q(robot, model, q)
        pin.framesForwardKinematics(model, data, qp)
        err["fk"] = max(err["fk"], np.abs(np.array(funcs["fk"](q)) - data.oMf[fid].homogeneous).max())
        for f, ref in (("base", pin.LOCAL_WORLD_ALIGNED), ("body", pin.LOCAL)):
            J = pin.computeFrameJacobian(model, data, qp, fid, ref)[:, cols]
            err[f] = max(err[f], np.abs(np.array(funcs[f](q)) - J).max())
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, fid, pin.WORLD)[:, cols]
        err["space"] = max(err["space"], np.abs(np.array(funcs["space"](q)) - J).max())
    return err


def inertial_error(text, base, tip):
    """Max abs difference of mass, COM and inertia (about the COM) of every moving link."""
    robot, _, model, _ = setup(text, base, tip)
    worst = 0.0
    for j in robot.joints:
        I = model.inertias[model.getJointId(j.name)]
        worst = max(worst, abs(float(j.link.mass) - I.mass),
                    np.abs(np.array(j.link.com, dtype=float).ravel() - I.lever).max(),
                    np.abs(np.array(j.link.inertia, dtype=float) - I.inertia).max())
    return worst


def arm_text(rel):
    return robot_data.urdf(rel).read_text(encoding="utf-8")


@pytest.mark.parametrize("arm, rel, base, tip", robot_data.ARMS, ids=[a[0] for a in robot_data.ARMS])
def test_arm_matches_pinocchio(arm, rel, base, tip):
    text = arm_text(rel)
    seed = sum(map(ord, arm))
    err = compare(text, base, tip, seed)
    assert max(err.values()) < TOL, (arm, err)


@pytest.mark.parametrize("arm, rel, base, tip", robot_data.ARMS, ids=[a[0] for a in robot_data.ARMS])
def test_arm_inertials_match_pinocchio(arm, rel, base, tip):
    # mass in kg, COM in m, inertia in kg m^2; products of a rotation and the URDF numbers: 1e-12
    assert inertial_error(arm_text(rel), base, tip) < 1e-12


def test_arm_chain_ends():
    """The chains the other tests use: dof and end links (documented in robot_data.ARMS)."""
    expected = {"panda": (7, "panda_link8"), "ur3": (6, "tool0"), "ur5": (6, "tool0"), "ur10": (6, "tool0"),
                "kinova": (6, "j2s6s200_end_effector"), "xarm7": (7, "link_eef"), "z1": (6, "link06"),
                "so100": (5, "gripper"), "so101": (5, "gripper_frame_link")}
    for arm, rel, base, tip in robot_data.ARMS:
        robot, *_ = setup(arm_text(rel), base, tip)
        assert (robot.n, robot.tip_link) == expected[arm], arm


def test_panda_full_model_tip_frame():
    """Against Pinocchio's *untruncated* Panda too: the frame panda_link8 does not depend on
    the bodies below it, so the pose and Jacobians agree with the full model (9 joints)."""
    rel = "panda_description/urdf/panda.urdf"
    text = arm_text(rel)
    robot, funcs, _, _ = setup(text, None, "panda_link8")
    model = pin.buildModelFromXML(text)
    data = model.createData()
    assert model.nv == 9                      # 7 arm joints + 2 fingers
    fid = model.getFrameId("panda_link8")
    for q in random_configurations(robot, seed=8):
        qp, cols = pinocchio_q(robot, model, q)
        pin.framesForwardKinematics(model, data, qp)
        assert np.abs(np.array(funcs["fk"](q)) - data.oMf[fid].homogeneous).max() < TOL
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL)[:, cols]
        assert np.abs(np.array(funcs["body"](q)) - J).max() < TOL


# --------------------------------------------------------------------------
# a synthetic URDF with what the real arms lack

SYNTHETIC = """<?xml version="1.0"?>
<robot name="synthetic-arm 2">
  <link name="world"/>
  <link name="pedestal">
    <inertial><origin xyz="0 0 0.2" rpy="0.1 0.2 0.3"/><mass value="9"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="pedestal"/><origin xyz="0.1 -0.2 0.3" rpy="0 0 0.7"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.01 0.02 0.1" rpy="0.3 -0.4 0.5"/><mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.04" iyz="0.003" izz="0.02"/></inertial>
  </link>
  <joint name="j1" type="continuous">
    <parent link="pedestal"/><child link="l1"/><origin xyz="0 0 0.4" rpy="0.05 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="bracket">
    <inertial><origin xyz="0.05 0 0" rpy="0 1.2 0"/><mass value="0.7"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="bracket_fix" type="fixed">
    <parent link="l1"/><child link="bracket"/><origin xyz="0.1 0 0.2" rpy="1.5707963267948966 0 0.2"/>
  </joint>
  <link name="camera">
    <inertial><origin xyz="0 0.01 0" rpy="0.4 0.4 0.4"/><mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0.0001" ixz="0" iyy="0.0006" iyz="0" izz="0.0007"/></inertial>
  </link>
  <joint name="camera_fix" type="fixed">
    <parent link="l1"/><child link="camera"/><origin xyz="-0.05 0.05 0.1" rpy="0 0 -1"/>
  </joint>
  <link name="fan"><inertial><mass value="0.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="fan_spin" type="continuous">
    <parent link="camera"/><child link="fan"/><axis xyz="0 1 0"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="bracket"/><child link="l2"/><origin xyz="0 0.1 0" rpy="0.2 0.3 -0.1"/>
    <axis xyz="0.3 0.4 1.2"/><limit lower="-2" upper="2.5" effort="10" velocity="2"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0" rpy="0 -0.6 0"/>
    <axis xyz="0.6 0 0.8"/><limit lower="-0.1" upper="0.3" effort="100" velocity="0.5"/>
    <dynamics damping="0.5" friction="1.5"/>
  </joint>
  <link name="l4">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3"/><child link="l4"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="5" velocity="3"/>
  </joint>
  <link name="flange">
    <inertial><origin xyz="0 0 0.01" rpy="0.1 0 0"/><mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="flange_fix" type="fixed">
    <parent link="l4"/><child link="flange"/><origin xyz="0 0 0.05" rpy="3.0 0 0"/>
  </joint>
  <link name="payload">
    <inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="payload_fix" type="fixed">
    <parent link="flange"/><child link="payload"/><origin xyz="0 0 0.1"/>
  </joint>
</robot>
"""


def test_synthetic_urdf_matches_pinocchio():
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # the non-unit axes of j2, j3 warn; tested in test_urdf
        robot, *_ = setup(SYNTHETIC, None, "flange")
    assert robot.joint_names == ["j1", "j2", "j3", "j4"]
    err = compare(SYNTHETIC, None, "flange", seed=2024)
    assert max(err.values()) < TOL, err


def test_synthetic_inertials_merge_like_pinocchio():
    """l1 carries bracket and camera (fixed to it) and the fan (behind a continuous joint off the
    chain: locked at 0, folded in), l4 carries the flange (the tip) and the payload fixed below it;
    with ``drop_below_tip`` the payload is left out (the bare flange)."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot, _, model, _ = setup(SYNTHETIC, None, "flange")
        bare = load_urdf_text(SYNTHETIC, tip="flange", drop_below_tip=True)
    masses = [float(j.link.mass) for j in robot.joints]
    assert masses == pytest.approx([2.5 + 0.7 + 0.3 + 0.2, 1.5, 0.8, 0.4 + 0.1 + 5], abs=1e-15)
    assert inertial_error(SYNTHETIC, None, "flange") < 1e-12
    assert [float(j.link.mass) for j in bare.joints] == pytest.approx([3.7, 1.5, 0.8, 0.5], abs=1e-15)
    assert any("drop-below-tip" in note for note in bare.notes)
    assert any("fan_spin = 0" in note for note in robot.notes)


def test_chain_from_a_non_root_base():
    """``--base``: the UR5 from ``shoulder_link`` (below world and base_link): the world frame
    is the shoulder frame and the chain has the 5 joints after it."""
    text = arm_text("ur_description/urdf/ur5_robot.urdf")
    robot, *_ = setup(text, "shoulder_link", "tool0")
    assert robot.joint_names[0] == "shoulder_lift_joint" and robot.n == 5
    err = compare(text, "shoulder_link", "tool0", seed=55)
    assert max(err.values()) < TOL, err
    assert inertial_error(text, "shoulder_link", "tool0") < 1e-12


def test_cli_eval_urdf_matches_pinocchio(capsys):
    """End to end: ``symkin eval panda.urdf fk|jacobian --tip panda_link8 --json``."""
    import json

    from symkin.cli import main
    path = robot_data.urdf("panda_description/urdf/panda.urdf")
    robot, _, model, fid = setup(path.read_text(encoding="utf-8"), None, "panda_link8")
    data = model.createData()
    q = random_configurations(robot, seed=3, count=1)[0]
    qp, cols = pinocchio_q(robot, model, q)
    pin.framesForwardKinematics(model, data, qp)
    qtext = ",".join(repr(float(x)) for x in q)
    assert main(["eval", str(path), "fk", "--tip", "panda_link8", f"--q={qtext}", "--json"]) == 0
    T = np.array(json.loads(capsys.readouterr().out)["value"])
    assert np.abs(T - data.oMf[fid].homogeneous).max() < TOL
    argv = ["eval", str(path), "jacobian", "--frame", "body", "--tip", "panda_link8", f"--q={qtext}", "--json"]
    assert main(argv) == 0
    J = np.array(json.loads(capsys.readouterr().out)["value"])
    assert np.abs(J - pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL)[:, cols]).max() < TOL
