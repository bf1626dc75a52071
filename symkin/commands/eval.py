"""``symkin eval ROBOT QUANTITY --q Q ...``: the numeric value of one quantity."""
from __future__ import annotations

import numpy as np

from ..cli import UserError, add_robot_args, apply_params, load_robot, parse_numbers, print_json
from ..functions import evaluable, evaluable_quantity, users_of


def add_args(p):
    add_robot_args(p)
    p.add_argument("quantity", metavar="QUANTITY", help=f"one of {', '.join(evaluable())}")
    p.add_argument("--q", required=True, help="joint positions, comma-separated")
    p.add_argument("--qd", help="joint velocities")
    p.add_argument("--qdd", help="joint accelerations")
    p.add_argument("--tau", help="joint torques/forces")
    p.add_argument("--frame", default=None, choices=["base", "space", "body"],
                   help=f"{_names('frame')}: the frame of the Jacobian and of the wrench (default base)")
    p.add_argument("--wrench", help=f"{_names('wrench')}: the tool wrench FX,FY,FZ,MX,MY,MZ in --frame")
    p.add_argument("--point", help=f"{_names('point')}: a point X,Y,Z in tool coordinates")
    p.add_argument("--link", default=None, metavar="NAME",
                   help=f"{_names('link')}: any link (frame) of the model "
                        "(default: the tool; required when the robot has several tips)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value for this call (repeatable)")
    p.add_argument("--no-friction", action="store_true", help=f"{_names('no_friction')}: rigid-body terms only")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _names(option: str) -> str:
    """``fk, jacobian, ...``: the quantities that read ``option`` (from the quantity table)."""
    return ", ".join(users_of(option))


def check_options(args, spec):
    """Refuse the options ``spec`` does not read (:meth:`~symkin.quantities.Quantity.eval_options`), not ignore them."""
    given = {k for k in ("qd", "qdd", "tau", "frame", "wrench", "point", "link") if getattr(args, k) is not None}
    if args.no_friction:
        given.add("no_friction")
    extra = sorted(given - spec.eval_options())
    if extra:
        flags = ", ".join("--" + k.replace("_", "-") for k in extra)
        raise UserError(f"{args.quantity} does not take {flags}")


def run(args) -> int:
    check_options(args, evaluable_quantity(args.quantity))
    robot = apply_params(load_robot(args), args.param)
    value = robot.evaluate(
        args.quantity, parse_numbers(args.q, "q"), qd=parse_numbers(args.qd, "qd"),
        qdd=parse_numbers(args.qdd, "qdd"), tau=parse_numbers(args.tau, "tau"), frame=args.frame or "base",
        point=parse_numbers(args.point, "point"), wrench=parse_numbers(args.wrench, "wrench"),
        friction=not args.no_friction, link=args.link)
    value = np.asarray(value, dtype=float) + 0.0      # + 0.0 turns -0.0 into 0.0
    if not np.all(np.isfinite(value)):
        raise UserError(f"{args.quantity} is not finite at this state (an overflow of the inputs or the "
                        f"model's values, or a singular mass matrix); nothing printed")
    if args.json:
        print_json({"robot": robot.name, "quantity": args.quantity, "value": value.tolist()}, args.quantity)
    else:
        with np.printoptions(precision=6, suppress=True, linewidth=120):
            print(value)
    return 0
