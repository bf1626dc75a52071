"""``symkin eval ROBOT QUANTITY --q Q ...``: the numeric value of one quantity."""
from __future__ import annotations

import json

import numpy as np

from ..cli import UserError, add_robot_args, apply_params, load_robot, parse_numbers
from ..functions import evaluable


def add_args(p):
    add_robot_args(p)
    p.add_argument("quantity", metavar="QUANTITY", help=f"one of {', '.join(evaluable())}")
    p.add_argument("--q", required=True, help="joint positions, comma-separated")
    p.add_argument("--qd", help="joint velocities")
    p.add_argument("--qdd", help="joint accelerations")
    p.add_argument("--tau", help="joint torques/forces")
    p.add_argument("--frame", default="base", choices=["base", "space", "body"],
                   help="frame of jacobian, jacobian_dot and the statics wrench (default base)")
    p.add_argument("--wrench", help="statics: the tool wrench FX,FY,FZ,MX,MY,MZ in --frame")
    p.add_argument("--point", help="fk: a point X,Y,Z in tool coordinates")
    p.add_argument("--link", default=None, metavar="NAME",
                   help="fk, jacobian, jacobian_dot, statics: any link (frame) of the model "
                        "(default: the tool; required when the robot has several tips)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value for this call (repeatable)")
    p.add_argument("--no-friction", action="store_true", help="tau/qdd: rigid-body terms only")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    if args.quantity not in evaluable():
        raise UserError(f"unknown quantity {args.quantity!r}; pick one of {', '.join(evaluable())}")
    robot = apply_params(load_robot(args), args.param)
    value = robot.evaluate(
        args.quantity, parse_numbers(args.q, "q"), qd=parse_numbers(args.qd, "qd"),
        qdd=parse_numbers(args.qdd, "qdd"), tau=parse_numbers(args.tau, "tau"), frame=args.frame,
        point=parse_numbers(args.point, "point"), wrench=parse_numbers(args.wrench, "wrench"),
        friction=not args.no_friction, link=args.link)
    value = np.asarray(value, dtype=float) + 0.0      # + 0.0 turns -0.0 into 0.0
    if args.json:
        print(json.dumps({"robot": robot.name, "quantity": args.quantity, "value": value.tolist()}))
    else:
        with np.printoptions(precision=6, suppress=True, linewidth=120):
            print(value)
    return 0
