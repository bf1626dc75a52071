"""``symkin draw ROBOT --q Q --out arm.png [--ellipsoid] [--size WxH] [--labels] [--view AZIM,ELEV]``: the
arm at a configuration; ``--trajectory traj.csv --out arm.gif``: an animation along a trajectory."""
from __future__ import annotations

import re

from ..errors import UserError, brief
from .verbosity import wrote
from .options import (add_robot_args, apply_params, check_output_file, configuration_option, integer_option,
                      load_robot, parse_numbers, write_output)

#: the longest --title accepted, the most --frames
MAX_TITLE = 200
MAX_FRAMES = 2000


def add_args(p):
    add_robot_args(p)
    p.add_argument("--q", help="joint positions, comma-separated (or --trajectory)")
    p.add_argument("--trajectory", metavar="TRAJ.csv",
                   help="animate the arm along a trajectory (CSV columns t, q_i, ...: symkin traj, plan, excite) "
                        "into a GIF --out")
    p.add_argument("--frames", type=integer_option, default=200, metavar="N",
                   help=f"--trajectory: at most N frames, evenly picked from the samples (default 200, at most {MAX_FRAMES})")
    p.add_argument("--labels", action="store_true", help="name the frames {0}, {1}, ..., the tool and the joints")
    p.add_argument("--view", metavar="AZIM,ELEV", help="the viewing direction of a 3-D drawing, in degrees")
    p.add_argument("--degrees", action="store_true",
                   help="--q: joint angles (revolute joints) in degrees, not radians")
    p.add_argument("--out", required=True, help="PNG file to write (a GIF with --trajectory)")
    p.add_argument("--ellipsoid", action="store_true",
                   help="draw the manipulability ellipsoid of the linear Jacobian at the tool")
    p.add_argument("--size", default="800x600", help="image size in pixels, WxH (default 800x600)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter's value (repeatable)")
    p.add_argument("--title", default=None, help="figure title")
    p.add_argument("--force", action="store_true", help="replace the --out file even if symkin did not write it")


def parse_size(text):
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text or "")
    if not m:
        raise UserError(f"--size {text!r}: expected WxH in pixels, e.g. 800x600")
    w, h = int(m.group(1)), int(m.group(2))
    if not (16 <= w <= 10000 and 16 <= h <= 10000):
        raise UserError(f"--size {text!r}: width and height must be between 16 and 10000 pixels")
    return w, h


def check_title(title):
    """A title is one line of printable text (it is drawn as it is written, no TeX)."""
    if title is None:
        return None
    if len(title) > MAX_TITLE:
        raise UserError(f"--title: {len(title)} characters; at most {MAX_TITLE}")
    if not all(ch.isprintable() for ch in title):
        raise UserError(f"--title {brief(title)}: give one line of printable text")
    return title


def parse_view(text):
    if text is None:
        return None
    values = parse_numbers(text, "--view")
    if len(values) != 2 or not all(-360 <= v <= 360 for v in values):
        raise UserError(f"--view {text!r}: give AZIM,ELEV in degrees (each from -360 to 360), e.g. 30,20")
    return tuple(values)


def run(args) -> int:
    from ..units import configuration
    size = parse_size(args.size)
    check_title(args.title)
    view = parse_view(args.view)
    animated = args.trajectory is not None
    suffix = ".gif" if animated else ".png"
    if not args.out.lower().endswith(suffix):
        raise UserError(f"--out {args.out!r}: symkin draw {'--trajectory writes a GIF' if animated else 'writes PNG files'}"
                        f" (name it {suffix})")
    if animated and args.q is not None:
        raise UserError("give --q (one drawing) or --trajectory (an animation), not both")
    if not animated and args.q is None:
        raise UserError("give the configuration: --q Q (or --trajectory TRAJ.csv for an animation)")
    if animated and args.ellipsoid:
        raise UserError("--ellipsoid: drawn on a single configuration (--q), not along a --trajectory")
    if not 1 <= args.frames <= MAX_FRAMES:
        raise UserError(f"--frames {args.frames}: give 1 to {MAX_FRAMES}")
    check_output_file(args.out, kind="draw", force=args.force)
    robot = apply_params(load_robot(args), args.param)
    if animated:
        if robot.multi_dof:
            raise UserError(f"--trajectory: a trajectory CSV holds q_1..q_n of 1-DoF joints; {robot.name} has "
                            f"multi-DoF joints (nq = {robot.nq}): draw its configurations one by one with --q")
        from ..identification.simulate import read_trajectory
        t, qs, _, _ = read_trajectory(args.trajectory, robot.n)
    else:
        q = configuration(robot, configuration_option(robot, args.q, "--q", args.degrees), "q")
    try:
        import matplotlib  # noqa: F401
        if animated:
            import PIL  # noqa: F401
    except ImportError:
        raise UserError("symkin draw needs matplotlib (and pillow for a GIF): pip install 'symkin[draw]'") from None
    from ..report import drawing
    if animated:
        count = []
        try:
            write_output(args.out, "draw", lambda tmp: count.append(drawing.animate(
                robot, t, qs, tmp, size=size, title=args.title, labels=args.labels, view=view,
                max_frames=args.frames)), force=args.force)
        except ValueError as exc:
            raise UserError(str(exc)) from None
        wrote(args.out, f"{size[0]}x{size[1]}, {count[0]} frames")
        return 0
    try:
        fig = drawing.draw(robot, q, ellipsoid=args.ellipsoid, size=size, title=args.title, labels=args.labels,
                           view=view)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    # an existing file only when it is an earlier `symkin draw` output (or with --force)
    write_output(args.out, "draw", lambda tmp: drawing.write_png(fig, tmp), force=args.force)
    wrote(args.out, f"{size[0]}x{size[1]}")
    return 0
