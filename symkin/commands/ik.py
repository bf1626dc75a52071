"""``symkin ik ROBOT (--pose X,Y,Z,ROLL,PITCH,YAW | --target-q Q) [--q0 Q] [--position-only | --mask C,...] [--json]``.

``--all`` prints every closed-form solution (``symkin.ik_all``): ``{"robot", "solutions",
"within_limits", "count", "time_s", "family", "notes"}``; ``--free NAME=VALUE`` gives a joint's
value (a 7-DoF arm's closed form needs one), ``--within-limits`` keeps the solutions within the limits.

Exit codes: 0 solved; 1 not solved (unreachable or out of time: ``success: false`` and the
best ``q`` found are still printed; ``--all``: no solution, ``count: 0``); 2 bad input (one
``error:`` line), also an arm without a closed form for ``--all`` / ``--method analytic``.
"""
from __future__ import annotations

import sys

import numpy as np

from ..errors import UserError
from .options import (add_robot_args, assignments, check_finite_option, check_finite_result, configuration_option,
                      load_robot, parse_numbers, print_json)

#: the longest --time-budget accepted [s]
MAX_TIME_BUDGET = 3600.0


def add_args(p):
    add_robot_args(p)
    target = p.add_mutually_exclusive_group(required=False)
    target.add_argument("--pose", metavar="X,Y,Z,ROLL,PITCH,YAW",
                        help="target tool pose: position [m] and roll-pitch-yaw [rad], R = Rz(yaw) Ry(pitch) Rx(roll)")
    target.add_argument("--target-q", metavar="Q", help="target: the tool pose at these joint values")
    target.add_argument("--target", action="append", default=None, metavar="FRAME=X,Y,Z[,ROLL,PITCH,YAW]",
                        help="a frame's target position (or pose); repeatable: several frames at once "
                             "(whole-body IK, on the Lie group of a floating base)")
    p.add_argument("--fixed", action="append", default=[], metavar="FRAME",
                   help="with --target: a frame held where it is at --q0 (a foot); repeatable")
    p.add_argument("--q0", metavar="Q", help="seed (default: the midpoint of the joint limits; "
                                             "--target: the neutral configuration)")
    p.add_argument("--degrees", action="store_true",
                   help="--q0, --target-q (revolute joints) and the ROLL,PITCH,YAW of --pose in degrees, not radians")
    p.add_argument("--position-only", action="store_true", help="reach the position, any orientation")
    p.add_argument("--mask", metavar="COMPONENTS",
                   help="reach these task components only, e.g. x,y,yaw (x, y, z: position; rx, ry, rz or "
                        "roll, pitch, yaw: rotation about the world axes); the others are free")
    p.add_argument("--method", default="auto",
                   choices=["auto", "lm", "ipopt", "newton", "pinv", "transpose", "dls", "analytic"],
                   help="solver (default auto: the fast damped-least-squares path, then IPOPT)")
    p.add_argument("--backend", default="auto", choices=["auto", "casadi", "c"],
                   help="fast path as compiled C (needs a C compiler; compiled once and cached) or by "
                        "CasADi; default auto: C when a compiler is found")
    p.add_argument("--tolerance", type=float, default=1e-5, help="success: both errors below this (m, rad)")
    p.add_argument("--time-budget", type=float, default=0.2, help="seconds for restarts (default 0.2)")
    p.add_argument("--seed", type=int, default=0, help="of the random restarts (default 0)")
    p.add_argument("--all", action="store_true",
                   help="every closed-form solution (from the arm's geometry; see docs/ik.md)")
    p.add_argument("--free", action="append", default=[], metavar="NAME=VALUE",
                   help="a joint given rather than solved (repeatable; e.g. q7 of a 7-DoF arm)")
    p.add_argument("--within-limits", action="store_true", help="--all: only the solutions within the joint limits")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def target_pose(robot, args):
    from .. import lie
    from ..engines import NUMPY
    from ..units import configuration
    if args.pose is not None:
        v = parse_numbers(args.pose, "pose")
        if len(v) != 6:
            raise UserError(f"--pose needs 6 numbers X,Y,Z,ROLL,PITCH,YAW, got {len(v)}")
        if not all(np.isfinite(v)):
            raise UserError("--pose contains a value that is not a finite number")
        if getattr(args, "degrees", False):
            v = v[:3] + [float(np.radians(a)) for a in v[3:]]
        return np.asarray(lie.xyz_rpy(np.array(v[:3]), v[3:], NUMPY), dtype=float)
    q = configuration(robot, configuration_option(robot, args.target_q, "--target-q",
                                                  getattr(args, "degrees", False)), "target-q")
    return np.array(robot.function("fk")(q), dtype=float)


def parse_free(items) -> dict:
    """``["q7=0.3", ...]`` -> ``{"q7": 0.3}`` (no eval)."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value) if sep and name.strip() else None
        except ValueError:
            out[name.strip()] = None
        if out[name.strip()] is None or not np.isfinite(out[name.strip()]):
            raise UserError(f"--free {item!r}: expected NAME=VALUE with a finite number")
    return out


def run_all(robot, T, args, free) -> int:
    from ..inverse_kinematics.closed_form import ik_all
    res = solved(lambda: ik_all(robot, T, free=free or None, within_limits=args.within_limits,   # no closed form
                                position_only=args.position_only))                            # (SpecError), bad --free

    def lines():
        yield f"{res.count} solution(s) ({res.family}), {res.time_s * 1e3:.3f} ms"
        for q, inside, notes in zip(res.solutions, res.within_limits, res.notes):
            line = f"q: {np.array2string(q, separator=', ')}" + ("" if inside else "  (outside the limits)")
            yield line + "".join(f"; {n}" for n in notes)
    show(res, robot, args, "ik", lines, res.solutions)
    return 0 if res.count else 1


def solved(solve, errors=(ValueError,)):
    """``solve()``; its ``errors`` (bad input) become one ``error:`` line."""
    try:
        return solve()
    except errors as exc:
        raise UserError(str(exc).splitlines()[0]) from None


def show(res, robot, args, what: str, lines, finite=()) -> None:
    """The result as JSON (``--json``) or as the lines ``lines()`` gives, NumPy printing 6 digits, once
    the numbers ``finite`` are checked finite (else one error, never ``inf`` or ``nan`` in the text)."""
    if args.json:
        print_json(res.as_dict(robot.name), what)
        return
    check_finite_result(what, *finite)
    with np.printoptions(precision=6, suppress=True, linewidth=120):
        for line in lines():
            print(line)


def run(args) -> int:
    from ..errors import InputError
    from ..units import vector
    from ..inverse_kinematics.solver import solve
    robot = load_robot(args)
    if robot.free_parameters:
        raise InputError(f"parameter {robot.free_parameters[0]} has no value; inverse kinematics needs numbers")
    if args.target or args.fixed:
        return run_targets(robot, args)
    if args.pose is None and args.target_q is None:
        raise UserError("give --pose, --target-q or --target FRAME=X,Y,Z[,ROLL,PITCH,YAW]")
    T = target_pose(robot, args)
    if robot.multi_dof:          # a floating robot: its tool is a frame target of the whole-body solver
        if args.all:
            raise UserError(f"--all: the closed form is for fixed-base chains of 1-DoF joints; {robot.name} has "
                            f"multi-DoF joints (nq = {robot.nq})")
        if len(robot.tips) != 1:
            raise UserError(f"{robot.name} has {len(robot.tips)} tips: name the frame, --target FRAME=X,Y,Z[,ROLL,PITCH,YAW]")
        return run_targets(robot, args, {robot.tips[0]: T})
    free = parse_free(args.free)
    if args.all:
        if args.mask:
            raise UserError("--mask does not go with --all (the closed form takes --position-only)")
        return run_all(robot, T, args, free)
    if args.within_limits:
        raise UserError("--within-limits goes with --all")
    if free and args.method != "analytic":
        raise UserError("--free goes with --all or --method analytic (the closed form)")
    q0 = None if args.q0 is None else vector(configuration_option(robot, args.q0, "--q0", args.degrees),
                                             robot.n, "q0")
    check_finite_option(args.tolerance, "--tolerance", low=0, high=1, low_open=True)
    check_finite_option(args.time_budget, "--time-budget", low=0, high=MAX_TIME_BUDGET, low_open=True)
    if args.seed < 0:
        raise UserError("--seed must not be negative")
    res = solved(lambda: solve(robot, T, q0=q0, method=args.method, position_only=args.position_only,
                               tolerance=args.tolerance, time_budget=args.time_budget, seed=args.seed,
                               backend=args.backend, free=free or None, mask=args.mask),
                 (ValueError, RuntimeError))        # bad input; backend c without a working compiler
    report_messages(res.messages)

    def lines():
        yield f"success: {str(res.success).lower()}"
        yield f"q: {np.array2string(res.q, separator=', ')}"
        yield f"position_error: {res.position_error:.3g} m"
        yield f"rotation_error: {res.rotation_error:.3g} rad"
        yield (f"iterations: {res.iterations}, attempts: {res.attempts}, time: {res.time_s * 1e3:.3f} ms, "
               f"method: {res.method}")
        if res.hint:
            yield f"hint: {res.hint}"
    show(res, robot, args, "the IK result", lines, [res.q, res.position_error, res.rotation_error])
    return 0 if res.success else 1


def parse_targets(items) -> dict:
    """``["hand=0.3,0.1,1.0", "foot=0,0,0,0,0,1.57"]`` -> ``{frame: xyz (3,) or pose (4, 4)}``."""
    from .. import lie
    from ..engines import NUMPY
    out = {}
    for name, values in assignments(items, "--target", form="FRAME=X,Y,Z[,ROLL,PITCH,YAW]").items():
        v = parse_numbers(values, f"target {name}")
        if len(v) not in (3, 6):
            raise UserError(f"--target {name}: 3 numbers (a position) or 6 (position, roll, pitch, yaw), got {len(v)}")
        if not all(np.isfinite(v)):
            raise UserError(f"--target {name}: a value is not a finite number")
        out[name] = np.array(v) if len(v) == 3 else np.asarray(lie.xyz_rpy(np.array(v[:3]), v[3:], NUMPY), dtype=float)
    return out


def run_targets(robot, args, targets=None) -> int:
    """``--target``/``--fixed`` (or ``targets``: the tool pose of a floating robot) through the whole-body solver."""
    import symkin
    from ..units import configuration
    what = "--target" if targets is None else f"{robot.name}'s whole-body solver (multi-DoF joints)"
    for flag in ("all", "position_only", "within_limits"):
        if getattr(args, flag):
            raise UserError(f"--{flag.replace('_', '-')} does not go with {what}")
    if args.mask or args.free or args.method != "auto":
        raise UserError(f"--mask, --free and --method do not go with {what} (several frames: one solver)")
    targets = parse_targets(args.target) if targets is None else targets
    q0 = None if args.q0 is None else configuration(robot, configuration_option(robot, args.q0, "--q0", args.degrees),
                                                    "q0")
    check_finite_option(args.tolerance, "--tolerance", low=0, high=1, low_open=True)
    with np.errstate(over="ignore", invalid="ignore"):      # an overflow: the result is checked below
        res = solved(lambda: symkin.ik(robot, targets, q0=q0, fixed=args.fixed, tolerance=args.tolerance,
                                       backend=args.backend),
                     (ValueError, RuntimeError))    # bad input; backend c without a working compiler

    def lines():
        yield f"success: {str(res.success).lower()}"
        yield f"q: {np.array2string(res.q, separator=', ')}"
        for name, (pe, re) in res.errors.items():
            rot = "" if re != re else f", rotation {re:.3g} rad"
            yield f"{name}: position {pe:.3g} m{rot}" + (" (fixed)" if name in args.fixed else "")
        yield f"iterations: {res.iterations}, time: {res.time_s * 1e3:.3f} ms"
    show(res, robot, args, "the IK result", lines, [res.q, *(pe for pe, _ in res.errors.values()),
                                                    *(re for _, re in res.errors.values() if re == re)])  # NaN: no rotation asked
    return 0 if res.success else 1


def report_messages(lines):
    """The solver libraries' output: all of it with ``--verbose``, else one summary line (none with ``--quiet``)."""
    from .verbosity import quiet, verbose
    if not lines or quiet():
        return
    if verbose():
        for line in lines:
            print(f"solver: {line}", file=sys.stderr)
    else:
        print(f"warning: the solver libraries reported {len(lines)} message{'s' if len(lines) != 1 else ''} "
              f"(first: {lines[0].strip()[:120]}); --verbose shows them", file=sys.stderr)
