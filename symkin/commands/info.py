"""``symkin info ROBOT [--json]``: what symkin models of a robot: joints with types and limits,
coordinates, locked and mimic joints, frames, tips (which, why, the likely tool frame), masses,
``nq``/``nv``, the base, named configurations (SRDF), the quantities and the loader's notes."""
from __future__ import annotations

import warnings

from .options import add_robot_args, load_robot, print_json


def add_args(p):
    add_robot_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    from ..io.info import describe, text
    with warnings.catch_warnings(record=True) as caught:   # the loader's warnings are part of the report
        warnings.simplefilter("always")
        robot = load_robot(args)
    default_tips = None
    if robot.convention.value in ("urdf", "mjcf"):
        default_tips = getattr(args, "tip", None) is None
    info = describe(robot, args.robot, default_tips, [w.message for w in caught])
    if args.json:
        print_json(info, "the robot's description")
    else:
        print(text(info))
    return 0
