"""Where the example-robot-data URDFs live (the wheel ships files, not a Python module)."""
from __future__ import annotations

import functools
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


# serial arms: (id, urdf path, base link, tip link); None means the default
ARMS = [
    ("panda", "panda_description/urdf/panda.urdf", None, "panda_link8"),
    ("ur3", "ur_description/urdf/ur3_robot.urdf", None, "tool0"),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None, "tool0"),
    ("ur10", "ur_description/urdf/ur10_robot.urdf", None, "tool0"),
    ("kinova", "kinova_description/robots/kinova.urdf", None, None),
    ("xarm7", "xarm_description/urdf/xarm7.urdf", None, None),
    ("z1", "z1_description/urdf/z1.urdf", None, None),
    ("so100", "so_arm_description/urdf/so100.urdf", None, None),
    ("so101", "so_arm_description/urdf/so101.urdf", None, None),
]
