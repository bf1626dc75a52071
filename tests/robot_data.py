"""Where the example-robot-data URDFs live (the wheel ships files, not a Python module),
which chain of each arm the tests use, and the matching Pinocchio model."""
from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import pytest


@functools.lru_cache(maxsize=None)
def robots_dir() -> Path | None:
    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError:
        return None
    for f in files:
        s = str(f)
        if s.endswith("panda_description/urdf/panda.urdf"):
            return Path(f.locate()).parents[2]
    return None


def urdf(relative: str) -> Path:
    """Path of e.g. ``panda_description/urdf/panda.urdf``; skips the test when it is absent."""
    d = robots_dir()
    if d is None or not (d / relative).is_file():
        pytest.skip(f"example-robot-data does not ship {relative}")
    return d / relative


# Serial arms: (id, urdf path, base link, tip link); None means the default (root / single leaf).
# Tips where the URDF has several leaves (or a gripper joint below the arm):
# * panda: panda_link8, the flange (the hand and its mimic fingers are below it);
# * ur*: tool0, the ROS-Industrial tool flange (ee_link and base are side leaves);
# * kinova: j2s6s200_end_effector (the fingers are the other leaves);
# * xarm7: link_eef, the single leaf (default);
# * z1: link06, the flange (gripperStator/jointGripper, the gripper, are below it);
# * so100: gripper, the link the wrist roll moves (the jaw joint below it is the gripper);
# * so101: gripper_frame_link, the fixed gripper frame on the wrist-roll link (the jaw is the other leaf).
ARMS = [
    ("panda", "panda_description/urdf/panda.urdf", None, "panda_link8"),
    ("ur3", "ur_description/urdf/ur3_robot.urdf", None, "tool0"),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None, "tool0"),
    ("ur10", "ur_description/urdf/ur10_robot.urdf", None, "tool0"),
    ("kinova", "kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector"),
    ("xarm7", "xarm_description/urdf/xarm7.urdf", None, None),
    ("z1", "z1_description/urdf/z1.urdf", None, "link06"),
    ("so100", "so_arm_description/urdf/so100.urdf", None, "gripper"),
    ("so101", "so_arm_description/urdf/so101.urdf", None, "gripper_frame_link"),
]


def truncated_urdf(text: str, base: str | None, tip: str) -> str:
    """The URDF reduced to what symkin models for the chain ``base`` -> ``tip``.

    Kept: the links from ``base`` to ``tip`` and the links rigidly (fixed-joint) attached to
    them, except everything below ``tip``. Dropped: the links above ``base``, the subtree of
    ``tip`` and side branches that start with a moving joint. Pinocchio's full model would
    add those as bodies (the fingers of the Panda hang on joint 7 there); building Pinocchio
    from this text gives the model symkin's dynamics should equal. Written independently of
    ``symkin.urdf`` on purpose.
    """
    root = ET.fromstring(text)
    joints = root.findall("joint")
    parent_of = {j.find("child").get("link"): j for j in joints}
    kids = {}
    for j in joints:
        kids.setdefault(j.find("parent").get("link"), []).append(j)
    if base is None:
        base = next(l.get("name") for l in root.findall("link") if l.get("name") not in parent_of)
    chain, n = [tip], tip
    while n != base:
        n = parent_of[n].find("parent").get("link")
        chain.append(n)
    keep = set(chain)
    stack = list(chain)
    while stack:
        n = stack.pop()
        if n == tip:
            continue
        for j in kids.get(n, []):
            c = j.find("child").get("link")
            if j.get("type") == "fixed" and c not in keep:
                keep.add(c)
                stack.append(c)
    for el in list(root):
        if el.tag == "link":
            if el.get("name") not in keep:
                root.remove(el)
            else:                       # geometry is irrelevant here (and may name missing meshes)
                for g in el.findall("visual") + el.findall("collision"):
                    el.remove(g)
        elif el.tag == "joint":
            p, c = el.find("parent").get("link"), el.find("child").get("link")
            if p not in keep or c not in keep or c == base:
                root.remove(el)
        elif el.tag != "material":      # transmissions, gazebo, ros2_control may name dropped joints
            root.remove(el)
    return ET.tostring(root, encoding="unicode")
