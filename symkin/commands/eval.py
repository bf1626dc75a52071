"""``symkin eval ROBOT QUANTITY --q Q ...``: the numeric value of one quantity; ``--input LOG... --out
OUT.parquet|csv``: its values at every state of a log (:mod:`symkin.batch`)."""
from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..functions import evaluable, evaluable_quantity, users_of
from .options import add_robot_args, configuration_option, apply_params, load_robot, parse_numbers, print_json


def add_args(p):
    add_robot_args(p)
    p.add_argument("quantity", metavar="QUANTITY", help=f"one of {', '.join(evaluable())}")
    p.add_argument("--q", default=None, help="the configuration, comma-separated (required without --input): nq "
                                             "entries (a free-flyer x, y, z, qx, qy, qz, qw first, a unit quaternion)")
    p.add_argument("--input", nargs="+", default=None, metavar="FILE_OR_GLOB",
                   help="evaluate at every state of these files (.csv, .parquet, .npz; columns q_i and, as the "
                        "quantity needs, qd_i, qdd_i, tau_i), streamed in chunks; needs --out")
    p.add_argument("--out", default=None, metavar="OUT.parquet|csv",
                   help="with --input: the file of values (columns t, then NAME_1.. or NAME_i_j)")
    p.add_argument("--degrees", action="store_true",
                   help="--q: joint angles (revolute joints) in degrees, not radians")
    p.add_argument("--force", action="store_true",
                   help="with --out: replace the file even if symkin did not write it")
    p.add_argument("--dask", default=None, metavar="ADDRESS|local:N",
                   help="with --input: one Dask task per file on the scheduler at ADDRESS or a local cluster of N "
                        "workers (pip install 'symkin[dask]')")
    p.add_argument("--qd", help="the velocity v: nv entries (a free-flyer [v; w] in its own frame first)")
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
    spec = evaluable_quantity(args.quantity)
    if args.input is not None or args.out is not None or args.dask is not None:
        return run_batch(args)
    if args.q is None:
        raise UserError("the following arguments are required: --q (or --input FILE... --out OUT.parquet for a log)")
    if args.force:
        raise UserError("--force applies with --input FILE... --out FILE")
    check_options(args, spec)
    robot = apply_params(load_robot(args), args.param)
    value = robot.evaluate(
        args.quantity, configuration_option(robot, args.q, "--q", args.degrees), qd=parse_numbers(args.qd, "qd"),
        qdd=parse_numbers(args.qdd, "qdd"), tau=parse_numbers(args.tau, "tau"), frame=args.frame or "base",
        point=parse_numbers(args.point, "point"), wrench=parse_numbers(args.wrench, "wrench"),
        friction=not args.no_friction, link=args.link)
    value = np.asarray(value, dtype=float) + 0.0      # + 0.0 turns -0.0 into 0.0
    if not np.all(np.isfinite(value)):
        raise UserError(f"{args.quantity} is not finite at this state (an overflow of the inputs or the "
                        f"model's values, or a singular mass matrix); nothing printed")
    if args.json:
        print_json({"robot": robot.name, "quantity": args.quantity, "nq": robot.nq, "nv": robot.nv,
                    "value": value.tolist()}, args.quantity)
    else:
        with np.printoptions(precision=6, suppress=True, linewidth=120):
            print(value)
    return 0


def run_batch(args) -> int:
    """``--input ... --out ...``: the quantity over a log, written as a table."""

    from ..batch import evaluate
    from .options import check_output_file, writing
    if args.dask is not None and args.input is None:
        raise UserError("--dask evaluates a log: give --input FILE... --out OUT.parquet")
    if args.input is None or args.out is None:
        raise UserError("--input and --out go together: symkin eval ROBOT QUANTITY --input FILE... --out OUT.parquet")
    given = [k for k in ("q", "qd", "qdd", "tau", "frame", "wrench", "point", "link") if getattr(args, k) is not None]
    given += ["degrees"] if args.degrees else []
    if given:
        raise UserError(f"--input reads the states from the files; {', '.join('--' + k for k in given)} "
                        f"do not apply")
    import glob
    import os
    inputs = {os.path.abspath(f) for pattern in args.input for f in (glob.glob(pattern) or [pattern])}
    if os.path.abspath(args.out) in inputs:
        raise UserError(f"--out {args.out}: it is one of the input files; write the values elsewhere")
    check_output_file(args.out, kind="eval", force=args.force)
    if not args.out.lower().endswith((".parquet", ".pq", ".csv")):
        raise UserError(f"--out {args.out!r}: batch values are written as .parquet or .csv")
    robot = apply_params(load_robot(args), args.param)
    with writing(args.out):
        rows = evaluate(robot, args.quantity, args.input, out=args.out, friction=not args.no_friction,
                        dask=args.dask, force=args.force)
    from .verbosity import wrote
    wrote(args.out, f"{rows} rows of {args.quantity}")
    return 0
