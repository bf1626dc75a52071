"""``symkin plan ROBOT --from Q0 (--to Q1 | --pose X,Y,Z,ROLL,PITCH,YAW) [--duration T | --min-time]
[--intervals N] [--out traj.csv] [--plot traj.png] [--json]``: trajectory optimisation (symkin.optimal_control).

Exit codes: 0 solved; 1 not solved (IPOPT's status is printed, e.g. ``Infeasible_Problem_Detected`` for a
duration too short for the torque limits, or an unreachable goal pose; no file is written); 2 bad input
(one ``error:`` line). IPOPT's progress goes to stderr, the result to stdout.
"""
from __future__ import annotations

import sys

import numpy as np

from ..errors import UserError
from ..limits import MAX_ANGLE, MAX_INTERVALS, MAX_PERIOD, MAX_POSITION, MAX_SUBSTEPS
from .verbosity import say, wrote
from .options import (add_robot_args, apply_params, check_output_file, configuration_option, integer_option, load_robot,
                      number_option, parse_numbers, print_json, write_output)


def add_args(p):
    add_robot_args(p)
    p.add_argument("--from", dest="start", required=True, metavar="Q0",
                   help="start configuration (at rest): numbers, or a named configuration (SRDF group state)")
    p.add_argument("--to", dest="goal", metavar="Q1",
                   help="goal configuration (at rest); with --pose, the seed of the goal's IK")
    p.add_argument("--pose", metavar="X,Y,Z,ROLL,PITCH,YAW",
                   help="goal tool pose: position [m] and roll-pitch-yaw [rad], R = Rz(yaw) Ry(pitch) Rx(roll)")
    p.add_argument("--from-qd", metavar="QD0", help="start velocity (default 0)")
    p.add_argument("--to-qd", metavar="QD1", help="goal velocity (default 0)")
    when = p.add_mutually_exclusive_group()
    when.add_argument("--duration", type=number_option, metavar="T",
                      help=f"duration [s] (default: long enough for the velocity limits, at least 1 s; at most "
                           f"{MAX_PERIOD:g})")
    when.add_argument("--min-time", action="store_true", help="minimise the duration instead of the torques")
    p.add_argument("--intervals", type=integer_option, default=50, metavar="N",
                   help=f"shooting intervals, torques held on each (default 50; N + 1 samples; at most {MAX_INTERVALS})")
    p.add_argument("--substeps", type=integer_option, default=1, metavar="S",
                   help=f"RK4 steps per interval (default 1; at most {MAX_SUBSTEPS})")
    p.add_argument("--acceleration-weight", type=number_option, default=1e-2, metavar="W",
                   help="minimum torque: add W * integral |qdd|^2 to the cost (default 1e-2)")
    p.add_argument("--no-friction", action="store_true", help="plan with the rigid-body dynamics alone")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="give a parameter without a value in the spec a value (repeatable)")
    p.add_argument("--backend", default="auto", choices=["auto", "c", "casadi"],
                   help="dynamics as compiled C (cached) or in CasADi (default auto: C when a compiler is found)")
    p.add_argument("--max-iterations", type=integer_option, default=1000, metavar="K",
                   help="IPOPT iterations (default 1000)")
    p.add_argument("--out", metavar="traj.csv", help="write the samples: t, q_i, qd_i, tau_i (1-based)")
    p.add_argument("--plot", metavar="traj.png", help="plot q, qd, tau against t with the limits")
    p.add_argument("--force", action="store_true",
                   help="replace the --out/--plot files even if symkin did not write them")
    p.add_argument("--json", action="store_true", help="print one JSON object (with the samples)")


def _goal_pose(text):
    from .. import lie
    from ..engines import NUMPY
    v = parse_numbers(text, "pose")
    if len(v) != 6:
        raise UserError(f"--pose needs 6 numbers X,Y,Z,ROLL,PITCH,YAW, got {len(v)}")
    if not all(np.isfinite(v)):
        raise UserError("--pose contains a value that is not a finite number")
    if max(abs(x) for x in v[:3]) > MAX_POSITION or max(abs(x) for x in v[3:]) > MAX_ANGLE:
        raise UserError(f"--pose: the position must be within {MAX_POSITION:g} m and the angles within "
                        f"{MAX_ANGLE:g} rad (docs/cli.md, 'Bounds')")
    return np.asarray(lie.xyz_rpy(np.array(v[:3]), v[3:], NUMPY), dtype=float)


def _progress():
    """IPOPT's iterations: every one on its own line with --verbose; on a terminal one line rewritten
    in place; otherwise none (the summary line says how many there were)."""
    from .verbosity import quiet, verbose
    tty = sys.stderr.isatty()
    if quiet() or not (tty or verbose()):
        return None
    tty = tty and not verbose()

    def report(k, cost, defect):
        line = f"plan: IPOPT iteration {k:4d}  cost {cost:.6g}  max defect {defect:.2e}"
        print(("\r" + line) if tty else line, end="" if tty else "\n", file=sys.stderr, flush=True)
    return report


def run(args) -> int:
    from ..optimal_control import PlanError, plan
    for option in ("out", "plot"):
        if getattr(args, option):
            check_output_file(getattr(args, option), f"--{option}", kind="plan", force=args.force)
    robot = apply_params(load_robot(args), args.param)
    if robot.multi_dof:
        raise UserError(robot.multi_dof_refusal(
            "symkin plan optimises the joint motion of 1-DoF robots (a floating base moves as the joints and "
            "contacts make it)"))
    if args.no_friction:
        robot = robot.without_friction()
    if args.goal is None and args.pose is None:
        raise UserError("give the goal: --to Q1 or --pose X,Y,Z,ROLL,PITCH,YAW")
    options = {"start": "from", "goal": "to", "from_qd": "from-qd", "to_qd": "to-qd"}
    # (no "outside the limits" warning: the planner refuses such a start or goal with an error)
    numbers = {k: (configuration_option(robot, getattr(args, k), f"--{option}", limits=False)
                   if k in ("start", "goal") else parse_numbers(getattr(args, k), option))
               for k, option in options.items()}
    pose = None if args.pose is None else _goal_pose(args.pose)
    report = _progress()
    try:
        traj = plan(robot, numbers["start"], numbers["goal"], pose=pose, duration=args.duration,
                    min_time=args.min_time, intervals=args.intervals, start_qd=numbers["from_qd"],
                    goal_qd=numbers["to_qd"], substeps=args.substeps, backend=args.backend,
                    max_iterations=args.max_iterations, acceleration_weight=args.acceleration_weight,
                    progress=report)
    except PlanError as exc:
        if report and sys.stderr.isatty():
            print(file=sys.stderr)
        print(f"error: {exc}", file=sys.stderr)
        if args.json:
            print_json({"robot": robot.name, "success": False, "status": "Unreachable_Goal_Pose"}, "plan")
        return 1
    except RuntimeError as exc:          # backend c without a working compiler
        raise UserError(str(exc).splitlines()[0]) from None
    if report and sys.stderr.isatty():
        print(file=sys.stderr)
    verdict = "solved" if traj.success else "NOT solved"
    say(f"plan: {verdict} in {traj.iterations} IPOPT iterations ({traj.time_s:.2f} s): {traj.status}")
    if traj.success:
        if args.out:
            text = traj.csv_text()

            def write_csv(tmp):
                with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
                    fh.write(text)
            write_output(args.out, "plan", write_csv, force=args.force)
            wrote(args.out, "the trajectory")
        if args.plot:
            write_output(args.plot, "plan", traj.plot, force=args.force, option="--plot")
            wrote(args.plot, "the plot")
    elif args.out or args.plot:
        say("plan: no file written (the problem was not solved)")
    if args.json:
        print_json(traj.as_dict(), "the planned trajectory")
    else:
        eff = traj.limits["tau"][1]
        peak = np.abs(traj.tau).max(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            used = np.where(np.isfinite(eff), peak / eff, np.nan)
        print(f"success: {str(traj.success).lower()} ({traj.status})")
        finite = "not finite (the solver met an overflow)"
        print(f"objective: minimum {traj.objective}; cost "
              + (f"{traj.cost:.6g}" if np.isfinite(traj.cost) else finite))
        print("duration: " + (f"{traj.duration:.4f} s" if np.isfinite(traj.duration) else finite)
              + f", {traj.intervals} intervals, {traj.intervals + 1} samples")
        if not np.all(np.isfinite(peak)):
            print(f"peak |tau|: {finite}")
        else:
            print(f"peak |tau|: {np.array2string(peak, precision=3, separator=', ')} N m"
                  + ("" if np.all(np.isnan(used)) else f" ({np.nanmax(used) * 100:.0f} % of the tightest limit)"))
        print(f"iterations: {traj.iterations}, time: {traj.time_s:.3f} s, backend: {traj.backend}")
    return 0 if traj.success else 1
