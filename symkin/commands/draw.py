"""``symkin draw ROBOT --q Q --out arm.png [--ellipsoid] [--size WxH]``: the arm at a configuration."""
from __future__ import annotations

import re

from ..errors import UserError, brief
from .verbosity import wrote
from .options import add_robot_args, configuration_option, apply_params, check_output_file, load_robot, write_output

#: the longest --title accepted
MAX_TITLE = 200


def add_args(p):
    add_robot_args(p)
    p.add_argument("--q", required=True, help="joint positions, comma-separated")
    p.add_argument("--degrees", action="store_true",
                   help="--q: joint angles (revolute joints) in degrees, not radians")
    p.add_argument("--out", required=True, help="PNG file to write")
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


def run(args) -> int:
    from ..evaluate import vector
    size = parse_size(args.size)
    check_title(args.title)
    if not args.out.lower().endswith(".png"):
        raise UserError(f"--out {args.out!r}: symkin draw writes PNG files (name it .png)")
    check_output_file(args.out, kind="draw", force=args.force)
    robot = apply_params(load_robot(args), args.param)
    q = vector(configuration_option(robot, args.q, "--q", args.degrees), robot.n, "q")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UserError("symkin draw needs matplotlib: pip install 'symkin[draw]'") from None
    from .. import drawing
    try:
        fig = drawing.draw(robot, q, ellipsoid=args.ellipsoid, size=size, title=args.title)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    # an existing file only when it is an earlier `symkin draw` output (or with --force)
    write_output(args.out, "draw", lambda tmp: drawing.write_png(fig, tmp), force=args.force)
    wrote(args.out, f"{size[0]}x{size[1]}")
    return 0
