"""``symkin info`` and SRDF named configurations, against example-robot-data's real files.

The expected coordinates, mimic joints, leaves (default tips) and locks are read from the URDF with
ElementTree here, independently of symkin's loader; the SRDF's group state is read the same way."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from helpers import one_error, run
from robot_data import urdf

PANDA = "panda_description/urdf/panda.urdf"
UR5 = "ur_description/urdf/ur5_robot.urdf"
ALLEGRO = "allegro_hand_description/urdf/allegro_right_hand.urdf"
BAXTER = "baxter_description/urdf/baxter.urdf"


def tree(path):
    """``(moving joints {name: (parent, child)}, mimic joints, leaf links)`` of a URDF, read directly."""
    root = ET.parse(path).getroot()
    joints, mimic, parents = {}, set(), set()
    for j in root.findall("joint"):
        parent, child = j.find("parent").get("link"), j.find("child").get("link")
        parents.add(parent)
        if j.get("type") != "fixed":
            joints[j.get("name")] = (parent, child)
            if j.find("mimic") is not None:
                mimic.add(j.get("name"))
    links = [lk.get("name") for lk in root.findall("link")]
    return joints, mimic, [lk for lk in links if lk not in parents], root


def chain_joints(root, tip):
    """The joints (moving or fixed) from the root link to ``tip``."""
    up = {j.find("child").get("link"): (j.get("name"), j.find("parent").get("link")) for j in root.findall("joint")}
    out, link = [], tip
    while link in up:
        name, link = up[link]
        out.append(name)
    return out


def info(capsys, *argv):
    rc, out, err = run(capsys, "info", *argv, "--json")
    assert rc == 0 and err == "", err
    return json.loads(out)


@pytest.mark.parametrize("relative", [PANDA, UR5, ALLEGRO, BAXTER])
def test_info_names_what_the_file_describes(capsys, relative):
    path = urdf(relative)
    joints, mimic, leaves, root = tree(path)
    d = info(capsys, str(path))
    # every moving joint is modelled (the default tips are every leaf reached through a moving joint)
    moving_leaves = [lf for lf in leaves if any(j in joints for j in chain_joints(root, lf))]
    assert sorted(d["tips"]) == sorted(moving_leaves)
    assert sorted(d["coordinates"]) == sorted(set(joints) - mimic)
    assert sorted(d["mimic"]) == sorted(mimic)
    assert d["locked"] == {}
    assert d["nq"] == d["nv"] == d["n"] == len(set(joints) - mimic)
    for row in d["joints"]:                          # parent and child link as the file says
        assert row["link"] == joints[row["name"]][1]
    urdf_limits = {j.get("name"): j.find("limit") for j in root.findall("joint")}
    for row in d["joints"]:
        lim = urdf_limits[row["name"]]
        if lim is not None and lim.get("lower") is not None and row["type"] == "revolute" and row["lower"] is not None:
            assert row["lower"] == pytest.approx(float(lim.get("lower")))
            assert row["upper"] == pytest.approx(float(lim.get("upper")))


def test_info_tips_and_locks_of_a_chosen_tip(capsys):
    path = urdf(BAXTER)
    joints, mimic, _, root = tree(path)
    d = info(capsys, str(path), "--tip", "left_gripper,right_gripper")
    on_chains = {j for t in ("left_gripper", "right_gripper") for j in chain_joints(root, t) if j in joints}
    assert sorted(d["coordinates"]) == sorted(on_chains - mimic)
    assert sorted(d["locked"]) == sorted(set(joints) - on_chains)      # off the chains: locked, with their mimics
    assert all(v == 0 for v in d["locked"].values())
    assert d["tips"] == ["left_gripper", "right_gripper"] and d["default_tips"] is False


def test_info_explains_the_fingers_and_suggests_the_tool(capsys):
    path = urdf(PANDA)
    rc, out, err = run(capsys, "info", str(path))
    assert rc == 0 and err == ""
    assert "panda_finger_joint1 is a coordinate because it is on the chain to the tip panda_leftfinger" in out
    assert "tool frame: probably panda_hand_tcp" in out and "--tip panda_hand_tcp" in out
    assert "mimic: 1 * panda_finger_joint1 + 0" in out            # the URDF's <mimic multiplier="1">
    ur5 = info(capsys, str(urdf(UR5)))
    assert ur5["tool"] == "tool0"


def test_wrong_length_q_says_why_the_robot_has_more_joints(capsys):
    rc, _, err = run(capsys, "eval", str(urdf(PANDA)), "fk", "--link", "panda_hand_tcp", "--q", "0,0,0,0,0,0,0")
    assert rc == 2
    one_error(err)
    assert "panda_finger_joint1" in err and "--tip panda_hand_tcp" in err and "7 coordinates" in err


def test_srdf_group_state_is_a_named_configuration(capsys):
    path = urdf(PANDA)
    srdf = path.parent.parent / "srdf" / "panda.srdf"
    state = {j.get("name"): float(j.get("value"))
             for j in ET.parse(srdf).getroot().find("group_state[@name='default']").findall("joint")}
    d = info(capsys, str(path))
    assert d["srdf"]["path"] == str(srdf)
    order = d["coordinates"]
    assert d["configurations"]["default"] == pytest.approx([state[n] for n in order])
    assert d["srdf"]["groups"]["arm"] == [f"panda_joint{i}" for i in range(1, 8)]
    rc, out, err = run(capsys, "eval", str(path), "fk", "--link", "panda_hand_tcp", "--q", "default", "--json")
    assert rc == 0 and err == ""
    numbers = ",".join(repr(state[n]) for n in order)
    rc, out2, _ = run(capsys, "eval", str(path), "fk", "--link", "panda_hand_tcp", "--q", numbers, "--json")
    assert np.allclose(json.loads(out)["value"], json.loads(out2)["value"], atol=0, rtol=0)


def test_named_configuration_on_a_reduced_model_warns_and_computes(capsys):
    rc, out, err = run(capsys, "eval", str(urdf(PANDA)), "fk", "--tip", "panda_hand_tcp", "--q", "default")
    assert rc == 0 and "[[" in out
    assert err.startswith("warning: ") and "panda_finger_joint1 (locked)" in err
    import symkin                                           # the Python API: robot.configurations, robot.locked
    arm = symkin.load(str(urdf(PANDA)), tip="panda_hand_tcp")
    assert len(arm.configurations["default"]) == arm.nq == 7
    assert arm.locked == {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}


def test_named_configuration_errors(capsys):
    rc, _, err = run(capsys, "eval", str(urdf(PANDA)), "fk", "--link", "panda_hand_tcp", "--q", "defualt")
    assert rc == 2 and "did you mean 'default'?" in one_error(err)
    rc, _, err = run(capsys, "eval", "planar2r", "fk", "--q", "home")
    assert rc == 2 and "no named configurations" in one_error(err) and "--srdf" in err
    rc, _, err = run(capsys, "info", str(urdf(UR5)), "--srdf", "missing.srdf")
    assert rc == 2 and "no such file" in one_error(err)


def test_srdf_given_explicitly(capsys, tmp_path):
    srdf = tmp_path / "arm.srdf"
    srdf.write_text('<robot name="planar2r"><group name="arm"><joint name="q1"/><joint name="q2"/></group>'
                    '<group_state name="ready" group="arm"><joint name="q1" value="0.5"/>'
                    '<joint name="q2" value="-0.25"/></group_state></robot>')
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", "ready", "--srdf", str(srdf), "--json")
    assert rc == 0, err
    rc, out2, _ = run(capsys, "eval", "planar2r", "fk", "--q", "0.5,-0.25", "--json")
    assert json.loads(out)["value"] == json.loads(out2)["value"]
    bad = tmp_path / "bad.srdf"
    bad.write_text('<robot><group_state name="x" group="g"><joint name="q1" value="abc"/></group_state></robot>')
    rc, _, err = run(capsys, "info", "planar2r", "--srdf", str(bad))
    assert rc == 2 and "not a finite number" in one_error(err)


def test_info_of_a_builtin(capsys):
    d = info(capsys, "puma560")
    assert d["nq"] == 6 and d["tips"] == ["tool"] and d["coordinates"] == [f"q{i}" for i in range(1, 7)]
    assert d["total_mass"] == pytest.approx(sum(j["mass"] for j in d["joints"]))
    assert "M" in d["quantities"] and "constraint" not in d["quantities"]
    d = info(capsys, "planar2r")                          # masses through the spec's parameters m1, m2
    assert [j["mass"] for j in d["joints"]] == [1.0, 0.8] and d["total_mass"] == pytest.approx(1.8)
    rc, _, err = run(capsys, "info", "pumma560")
    assert rc == 2 and "did you mean 'puma560'?" in one_error(err)


def test_info_of_a_floating_base_says_what_the_base_is(capsys):
    """On --floating-base the base link is the floating body, not the world frame (the header said so);
    a description that floats by itself keeps its world body as the world frame."""
    rc, out, _ = run(capsys, "info", "planar2r", "--floating-base")
    assert rc == 0 and "base: base (the floating body, on the free-flyer 'root_joint' from the world frame)" in out
    rc, out, _ = run(capsys, "info", "planar2r")
    assert rc == 0 and "base: base (the world frame)" in out
