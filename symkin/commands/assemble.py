"""``symkin assemble ROBOT --q Q_INDEPENDENT [--seed Q] [--json]``: the forward kinematics of a parallel
robot -- every joint from the independent (actuated) ones, by Newton's method (docs/constraints.md).

Exit 0 with the joint vector; exit 1 when the loops cannot be closed (one ``error:`` line with the
residual; with ``--json`` the object says ``"success": false`` and gives the best ``q`` found)."""
from __future__ import annotations

import sys

import numpy as np

from .options import add_robot_args, apply_params, load_robot, parse_numbers, print_json


def add_args(p):
    add_robot_args(p)
    p.add_argument("--q", required=True, help="the independent (actuated) joint values, comma-separated")
    p.add_argument("--seed", default=None, help="a starting guess: every joint, or the dependent ones (the branch)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value for this call (repeatable)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    from ..constraints.assemble import AssemblyError, assemble
    robot = apply_params(load_robot(args), args.param)
    qi = parse_numbers(args.q, "q")
    seed = parse_numbers(args.seed, "seed")
    try:
        a = assemble(robot, qi, seed=seed, full=True)
    except AssemblyError as exc:
        if args.json:
            print_json({"robot": robot.name, "success": False, "q": exc.q.tolist(), "residual": exc.residual,
                        "iterations": exc.iterations}, "q")
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print_json({"robot": robot.name, "success": True, "q": a.q.tolist(), "residual": a.residual,
                    "iterations": a.iterations, "joints": robot.joint_names,
                    "independent": [robot.joint_names[k] for k in a.independent]}, "q")
    else:
        with np.printoptions(precision=6, suppress=True, linewidth=120):
            print(a.q + 0.0)
    return 0
