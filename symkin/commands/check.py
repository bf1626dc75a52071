"""``symkin check ROBOT [--samples N] [--seed S] [--json]``: the model's identities at random states.

Exit code 0 when every check passes, 1 when one fails (the table says which), 2 for bad input.
"""
from __future__ import annotations

import math

from ..errors import UserError
from ..limits import MAX_SEED
from ..printing import display_width
from .options import add_robot_args, apply_params, load_robot, print_json


def add_args(p):
    add_robot_args(p)
    p.add_argument("--samples", type=int, default=20, help="random states (default 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="give a parameter without a value in the spec a value (repeatable)")
    p.add_argument("--json", action="store_true", help="print one JSON object")

def run(args) -> int:
    from ..checks import check_model, has_mass
    if args.samples < 1 or args.samples > 100000:
        raise UserError("--samples: must be between 1 and 100000")
    if not 0 <= args.seed <= MAX_SEED:
        raise UserError(f"--seed {args.seed}: must be from 0 to 2^63 - 1")
    robot = apply_params(load_robot(args), args.param)
    try:
        report = check_model(robot, samples=args.samples, seed=args.seed)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.json:
        print_json(report.as_dict(), "a check value")
        return 0 if report.passed else 1
    print(f"{robot.name}: {args.samples} random states within the joint limits (seed {args.seed})")
    width = max(display_width(c.name) for c in report.checks)
    for c in report.checks:
        verdict = "skipped" if c.skipped else "ok" if c.passed else "FAILED"
        name = c.name + " " * (width - display_width(c.name))
        value = f"{c.value:9.2e}" if math.isfinite(c.value) else "not finite"
        line = f"  {name}  {value:>9} {c.relation:>2} {c.bound:<7.0e}  {verdict}"
        print(line + (f"  ({c.detail})" if c.detail else ""))
    if not has_mass(robot):
        print("  (no link has mass or inertia: the dynamics checks do not apply)")
    failed = [c for c in report.checks if not c.passed]
    print(f"all {len(report.checks)} checks passed" if not failed else
          f"{len(failed)} of {len(report.checks)} checks FAILED")
    return 0 if not failed else 1
