"""``symkin traj ROBOT --from Q0 --to Q1 [--quintic|--trapezoidal] [--cartesian] [--duration T]
[--samples N] --out traj.csv [--plot traj.png]``: a simple trajectory, rest to rest: each joint on
its own (the Robotics Toolbox's ``jtraj`` / ``trapezoidal``; :mod:`symkin.optimal_control.trajectories`)
or, with ``--cartesian``, the tool on the straight line between the two poses with the same timing
law, its orientation by slerp, the joints by inverse kinematics (``ctraj``;
:mod:`symkin.optimal_control.cartesian`). The CSV has columns ``t, q_i, qd_i, qdd_i`` (what ``symkin
draw --trajectory``, ``simulate`` and ``identify`` read)."""
from __future__ import annotations

from ..errors import UserError
from .verbosity import wrote
from .options import (add_robot_args, apply_params, check_output_file, integer_option, load_robot, number_option,
                      parse_numbers, write_output)

#: the longest --duration accepted [s], and the most --samples
MAX_DURATION = 1e4
MAX_SAMPLES = 100_000


def add_args(p):
    add_robot_args(p)
    p.add_argument("--from", dest="start", required=True, metavar="Q0", help="start configuration (at rest)")
    p.add_argument("--to", dest="goal", required=True, metavar="Q1", help="goal configuration (at rest)")
    kind = p.add_mutually_exclusive_group()
    kind.add_argument("--quintic", dest="kind", action="store_const", const="quintic",
                      help="quintic polynomial, zero velocity and acceleration at both ends (the default)")
    kind.add_argument("--trapezoidal", dest="kind", action="store_const", const="trapezoidal",
                      help="trapezoidal velocity: constant acceleration for T/3, cruise, deceleration for T/3")
    p.add_argument("--cartesian", action="store_true",
                   help="move the tool on the straight line from the pose of --from to that of --to (orientation "
                        "by slerp), the timing law --quintic or --trapezoidal; the joints by inverse kinematics")
    p.add_argument("--duration", type=number_option, default=2.0, metavar="T",
                   help=f"duration [s] (default 2; at most {MAX_DURATION:g})")
    p.add_argument("--samples", type=integer_option, default=101, metavar="N",
                   help=f"samples from t = 0 to T, both included (default 101; 2 to {MAX_SAMPLES})")
    p.add_argument("--degrees", action="store_true", help="--from/--to: joint angles in degrees, not radians")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="give a parameter without a value in the spec a value (repeatable)")
    p.add_argument("--out", required=True, metavar="traj.csv", help="write the samples: t, q_i, qd_i, qdd_i (1-based)")
    p.add_argument("--plot", metavar="traj.png", help="plot q, qd, qdd against t")
    p.add_argument("--force", action="store_true", help="replace the --out/--plot files even if symkin did not write them")


def run(args) -> int:
    from ..optimal_control.trajectories import joint_trajectory
    from ..units import joint_positions
    if not args.out.lower().endswith(".csv"):
        raise UserError(f"--out {args.out!r}: the trajectory is a CSV file (name it .csv)")
    if args.plot is not None and not args.plot.lower().endswith(".png"):
        raise UserError(f"--plot {args.plot!r}: the plot is a PNG file (name it .png)")
    for option in ("out", "plot"):
        if getattr(args, option):
            check_output_file(getattr(args, option), f"--{option}", kind="traj", force=args.force)
    if not 0 < args.duration <= MAX_DURATION:
        raise UserError(f"--duration {args.duration:g}: give a duration in seconds, above 0 and at most {MAX_DURATION:g}")
    if not 2 <= args.samples <= MAX_SAMPLES:
        raise UserError(f"--samples {args.samples}: give 2 to {MAX_SAMPLES} samples")
    robot = apply_params(load_robot(args), args.param)
    if robot.multi_dof:
        raise UserError(robot.multi_dof_refusal(
            "symkin traj interpolates the joints of 1-DoF robots between two configurations; symkin simulate "
            "and identify take a logged trajectory of such a robot"))
    ends = []
    for option, text in (("--from", args.start), ("--to", args.goal)):
        q = parse_numbers(text, option)
        if len(q) != robot.n:
            raise UserError(f"{option}: {len(q)} values; {robot.name} has {robot.n} joints")
        ends.append(joint_positions(robot, q, option, args.degrees))
    kind = args.kind or "quintic"
    if args.cartesian:
        from ..optimal_control.cartesian import LineError, cartesian_trajectory
        try:
            t, q, qd, qdd, poses = cartesian_trajectory(robot, ends[0], ends[1], args.duration, kind, args.samples)
        except LineError as exc:
            raise UserError(f"--cartesian: {exc}") from None
        tool = poses[:, :3, 3]
    else:
        t, q, qd, qdd = joint_trajectory(ends[0], ends[1], args.duration, kind, args.samples)
        tool = None
    t, q, qd, qdd = (x + 0.0 for x in (t, q, qd, qdd))  # no -0.0
    from ..identification.data import write_csv
    write_output(args.out, "traj", lambda tmp: write_csv(tmp, t, {"q": q, "qd": qd, "qdd": qdd}), force=args.force)
    if args.plot:
        write_output(args.plot, "traj", lambda tmp: _plot(robot, kind, t, q, qd, qdd, tmp, tool), force=args.force,
                     option="--plot")
    for path in (args.out, args.plot):
        if path:
            wrote(path)
    return 0


def _plot(robot, kind, t, q, qd, qdd, path, tool=None):
    try:
        import matplotlib
    except ImportError:
        raise UserError("--plot needs matplotlib: pip install 'symkin[draw]'") from None
    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7.0, 7.0 if tool is None else 9.0), dpi=100)
    axes = fig.subplots(3 if tool is None else 4, 1, sharex=True)
    if tool is not None:                       # the tool's origin: each coordinate a multiple of s(t)
        for k, name in enumerate("xyz"):
            axes[3].plot(t, tool[:, k], label=name)
        axes[3].set_ylabel("tool (m)")
        axes[3].grid(True, alpha=0.3)
        axes[3].legend(fontsize=7, ncol=3)
    for ax, data, label in zip(axes, (q, qd, qdd), ("q", "q̇", "q̈")):
        for k in range(robot.n):
            ax.plot(t, data[:, k], label=f"{label}_{k + 1}")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=min(robot.n, 4))
    axes[-1].set_xlabel("t (s)")
    axes[0].set_title(f"{robot.name}: {kind} {'Cartesian line' if tool is not None else 'trajectory'}", fontsize=10)
    fig.savefig(path, format="png", dpi=fig.dpi)
