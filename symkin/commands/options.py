"""What the subcommands share: the ROBOT argument and its model options, numbers and ``NAME=VALUE``
items from the command line, JSON on stdout, and checked output paths.

Every helper raises :class:`~symkin.errors.UserError` with one line for the user (``main`` in
:mod:`symkin.cli` prints it as ``error: ...`` and returns 2).
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import re

from ..errors import UserError, brief


def add_robot_args(p, chain_options=True):
    """The ROBOT argument and, for description files (URDF, xacro, MJCF), the model options."""
    p.add_argument("robot", metavar="ROBOT",
                   help="built-in name, .yaml/.yml spec, .urdf, .xacro/.urdf.xacro, or MJCF .xml file")
    p.add_argument("--floating-base", action="store_true",
                   help="put the robot on a free-flyer joint: q = [x, y, z, qx, qy, qz, qw, joints...] (nq), "
                        "velocities [v; w] of the base in its own frame, then the joints (nv)")
    if chain_options:
        g = p.add_argument_group(
            "description files (URDF, xacro, MJCF)",
            "A .xacro file is a program: symkin expands it in a separate sandbox process with an empty "
            "environment (--xacro-env), reading only the xacro's own folder and --xacro-package folders, "
            "never writing files or running commands, within 20 s CPU and 1 GiB; ${...} may hold "
            "arithmetic, literals, property references and xacro's functions only (--trust-xacro: any "
            "expression xacro allows, still sandboxed). See 'xacro files' in docs/spec.md.")
        g.add_argument("--base", default=None, help="the link the world frame is fixed to (default: the root)")
        g.add_argument("--tip", default=None, metavar="LINK[,LINK...]",
                       help="the tool frame(s) (default: every leaf, the whole tree)")
        g.add_argument("--lock", action="append", default=[], metavar="JOINT=VALUE",
                       help="lock a joint off the chains to the tips at VALUE (default 0 clipped into its "
                            "limits); repeatable")
        g.add_argument("--drop-below-tip", action="store_true",
                       help="leave out what hangs below the tips (a hand on the flange): the bare arm")
        g.add_argument("--srdf", default=None, metavar="FILE",
                       help="the SRDF whose group states are named configurations (--q ready); default: "
                            "STEM.srdf beside the file, or ../srdf/STEM.srdf")
        g.add_argument("--xacro-arg", action="append", default=[], metavar="NAME=VALUE",
                       help="an <xacro:arg> value for a .xacro file; repeatable")
        g.add_argument("--xacro-env", action="append", default=[], metavar="NAME",
                       help="let the xacro read this environment variable ($(env NAME), $(optenv NAME)); "
                            "repeatable (default: none -- a xacro is expanded in a sandbox process with an "
                            "empty environment, reading only its own folder, no commands, no file writes)")
        g.add_argument("--xacro-package", action="append", default=[], metavar="NAME=DIR",
                       help="$(find NAME) is DIR, and the xacro may read files there; repeatable")
        g.add_argument("--trust-xacro", action="store_true",
                       help="allow any ${...} Python expression xacro allows (default: arithmetic, "
                            "literals, property references and xacro's functions only); the sandbox stays")
    c = p.add_argument_group("closed loops and contacts")
    c.add_argument("--actuated", default=None, metavar="JOINT[,JOINT...]",
                   help="the actuated (independent) joints of a closed mechanism (default: the spec's "
                        "actuated:, else a rank-revealing choice)")
    c.add_argument("--ignore-constraints", action="store_true",
                   help="leave the closed loops out (spec constraints:, MJCF <equality>): the open tree")
    c.add_argument("--contact", action="append", default=[], metavar="FRAME[:point|pose]",
                   help="hold FRAME on the world where it is at q = 0 (a point contact, or a pose); repeatable")


def load_robot(args):
    from ..io import load
    return load(args.robot, base=getattr(args, "base", None), tip=getattr(args, "tip", None),
                lock=assignments(getattr(args, "lock", []), "--lock", numeric=True) or None,
                drop_below_tip=getattr(args, "drop_below_tip", False),
                xacro_args=assignments(getattr(args, "xacro_arg", []), "--xacro-arg") or None,
                xacro_env=tuple(getattr(args, "xacro_env", []) or ()),
                xacro_packages=assignments(getattr(args, "xacro_package", []), "--xacro-package") or None,
                trust_xacro=getattr(args, "trust_xacro", False),
                floating_base=getattr(args, "floating_base", False),
                contacts=getattr(args, "contact", None) or None, actuated=getattr(args, "actuated", None),
                ignore_constraints=getattr(args, "ignore_constraints", False), srdf=getattr(args, "srdf", None))


#: a configuration given by name (``--q ready``): an identifier, not a number
_CONFIG_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*")


def configuration_option(robot, text, option: str = "--q", degrees: bool = False, limits: bool = True):
    """A configuration as typed: comma-separated numbers (degrees for revolute joints with
    ``degrees``), or the name of one of ``robot.configurations`` (an SRDF group state, in radians);
    with the warnings of :func:`symkin.units.joint_positions` (limits -- unless ``limits=False``, for a
    command that refuses a configuration outside them --, degrees by mistake)."""
    from ..units import joint_positions
    if text is None:
        return None
    t = str(text).strip()
    if _CONFIG_NAME.fullmatch(t) and t.lower() not in ("inf", "infinity", "nan"):
        from ..io.srdf import named_configuration
        return joint_positions(robot, named_configuration(robot, t, option), option, False, limits)
    return joint_positions(robot, parse_numbers(t, option.lstrip("-")), option, degrees, limits)


def assignments(items, option, numeric=False, form="NAME=VALUE"):
    """``["a=1", ...]`` -> ``{"a": 1.0}`` (``numeric``) or ``{"a": "1"}``; one error line for a bad item
    (``form``: what an item looks like, named in the error)."""
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UserError(f"{option} {item!r}: expected {form}")
        if name in out:
            raise UserError(f"{option} {name}: given twice")
        if numeric:
            try:
                out[name] = float(value)
            except ValueError:
                raise UserError(f"{option} {item!r}: {value!r} is not a number") from None
            if not math.isfinite(out[name]):
                raise UserError(f"{option} {item!r}: the value must be finite")
        else:
            out[name] = value
    return out


#: a number on the command line: decimal with optional sign, fraction and exponent (not Python's
#: ``1_0`` or ``0x10``); ``inf`` and ``nan`` are read so that the finiteness checks can name them
NUMBER = re.compile(r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|inf|infinity|nan)", re.IGNORECASE)


def parse_number(text, what):
    """One number as written in decimal (``NUMBER``), or one :class:`UserError` naming ``what``."""
    t = str(text).strip()
    if not NUMBER.fullmatch(t):
        raise UserError(f"{what}: {brief(t)} is not a number (decimal digits, '.', 'e'; comma-separated)")
    return float(t)


def parse_numbers(text, name):
    """``"0.1,0.2,-1e-3"`` -> list of floats (no eval)."""
    if text is None:
        return None
    items = [t.strip() for t in str(text).split(",")]
    if items == [""]:
        return []
    return [parse_number(t, f"--{name}") for t in items]


def check_finite_option(value, option, low=None, high=None, low_open=False):
    """A numeric option must be a finite number within ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    if value is None:
        return value
    ok = isinstance(value, (int, float)) and math.isfinite(value)
    if ok and low is not None:
        ok = value > low if low_open else value >= low
    if ok and high is not None:
        ok = value <= high
    if not ok:
        lo = "" if low is None else (f"above {low:g}" if low_open else f"at least {low:g}")
        hi = "" if high is None else f"at most {high:g}"
        rng = " and ".join(x for x in (lo, hi) if x)
        raise UserError(f"{option}: {brief(value)} must be a finite number{(' ' + rng) if rng else ''}")
    return value


def print_json(obj, what: str):
    """Print one JSON object; a value that is not finite is an error naming ``what`` (JSON has no
    Infinity or NaN: ``json.dumps`` would write invalid JSON)."""
    import json
    try:
        text = json.dumps(obj, allow_nan=False)
    except ValueError:
        raise UserError(f"{what} is not finite (an overflow, or a singular model at this state); "
                        f"nothing printed") from None
    print(text)


def check_finite_result(what: str, *values):
    """The text output's counterpart of :func:`print_json`: a value to be printed that is not finite
    is one error line (never ``inf`` or ``nan`` on the screen)."""
    import numpy as np
    for v in values:
        if not np.all(np.isfinite(np.asarray(v, dtype=float))):
            raise UserError(f"{what} is not finite (an overflow, or a singular model at this state); "
                            f"nothing printed")


def parse_params(items):
    """``["m1=2.0", ...]`` -> ``{"m1": 2.0}`` (no eval)."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise UserError(f"--param {brief(item)}: expected NAME=VALUE")
        out[name.strip()] = parse_number(value, f"--param {brief(item)}")
        if not math.isfinite(out[name.strip()]):
            raise UserError(f"--param {item!r}: the value must be finite")
    return out


def apply_params(robot, items):
    """The robot with ``--param NAME=VALUE`` items applied (one place for every command)."""
    params = parse_params(items)
    if not params:
        return robot
    try:
        return robot.with_parameters(params)
    except KeyError as exc:
        raise UserError(f"--param: {exc.args[0]}") from None


def check_output_file(path: str, option: str = "--out", kind: str | None = None, force: bool = False) -> str:
    """A file path symkin may write: its directory exists, and it is not itself a directory; with
    ``kind``, what is there now may be replaced (an earlier ``symkin KIND`` output, or ``force``)."""
    check_output_path(path, option)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise UserError(f"{option}: directory {directory!r} does not exist")
    if os.path.isdir(path):
        raise UserError(f"{option} {path!r}: is a directory; give a file name")
    if not os.access(directory, os.W_OK):
        raise UserError(f"{option} {path!r}: the directory {directory!r} is not writable")
    if kind is not None:
        from ..output import check_replaceable
        check_replaceable(path, kind, force=force, option=option)
    return path


def check_output_path(path, option: str = "--out") -> str:
    """An output path (file or directory) must be given: ``--out ""`` would mean the current directory."""
    if path is None or not str(path).strip():
        raise UserError(f"{option}: empty path; give a file or directory name")
    if "\x00" in str(path):
        raise UserError(f"{option}: the path contains a NUL character")
    return path


@contextlib.contextmanager
def writing(path: str, option: str = "--out"):
    """``with writing(path): ...`` -- an ``OSError`` while writing ``path`` is one ``error:`` line."""
    try:
        yield
    except OSError as exc:
        raise UserError(f"{option} {path!r}: cannot write: {exc.strerror or exc}") from None


def number_option(text):
    """``type=`` of a numeric option: decimal as written (:data:`NUMBER`), not Python's ``1_0``/fullwidth digits."""
    t = str(text).strip()
    if not NUMBER.fullmatch(t):
        raise argparse.ArgumentTypeError(f"{brief(t)} is not a number (decimal digits, '.', 'e')")
    return float(t)


def integer_option(text):
    """``type=`` of an integer option: ASCII decimal digits with an optional sign."""
    t = str(text).strip()
    if not re.fullmatch(r"[+-]?[0-9]{1,30}", t):
        raise argparse.ArgumentTypeError(f"{brief(t)} is not an integer (decimal digits)")
    return int(t)


def write_output(path: str, kind: str, write, *, force: bool = False, option: str = "--out") -> None:
    """Every file a command writes goes through here: ``write(tmp_path)`` fills a temporary file that
    :func:`symkin.output.write_file` renames over ``path`` (never following a link there), replacing
    an existing file only when it is an earlier ``symkin KIND`` output or with ``force``; an OSError
    (a full disk, a read-only folder) is one ``error:`` line and nothing is left behind."""
    from ..output import write_file
    with writing(path, option):
        write_file(path, kind, write, force=force, option=option)
