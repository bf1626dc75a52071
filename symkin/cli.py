"""The ``symkin`` command line: ``main(argv=None)`` so tests call it in-process.

Each subcommand is a module in :mod:`symkin.commands` with ``add_args(parser)`` and
``run(args) -> int``. Bad input raises :class:`UserError` (or SpecError / InputError);
``main`` prints one ``error:`` line to stderr and returns 2, never a traceback.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import math
import os
import re
import sys
import warnings

from .errors import UserError, brief  # noqa: F401  (symkin.cli.UserError)

COMMANDS = {
    "robots": "list the built-in robots: name, convention, dof",
    "eval": "numeric value of one quantity (fk, jacobian, M, C, g, tau, qdd)",
    "derive": "the symbolic equations, textbook style",
    "export": "generated code: C, a NumPy-only Python module, CasADi functions",
    "ik": "inverse kinematics",
    "draw": "draw the arm at a configuration (PNG)",
    "plan": "trajectory optimisation: minimum-torque or minimum-time motion within the limits (IPOPT)",
    "check": "check the model's identities (R Rᵀ = I, J q̇ = d/dt FK, M SPD, Ṁ − 2C skew, ...) at random states",
    "excite": "an excitation trajectory for identification (Fourier series, minimum cond(Y_b))",
    "identify": "identify the dynamic parameters from measured positions and torques (CSV)",
    "assemble": "close the loops of a parallel robot: every joint from the independent ones (Newton)",
    "init": "write a commented template robot spec (SPEC.yaml) to start from",
    "simulate": "torques of the robot's own model along a trajectory, with seeded noise (to try identify)",
}




class ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print usage and exit; we raise instead
        from .suggest import argparse_hint
        raise UserError(f"{self.prog}: {message}{argparse_hint(message, self)}")


def build_parser(argv=None):
    """The parser. Only the subcommand that ``argv`` names is imported and given its options (each
    command module may import SymPy, CasADi or matplotlib): ``symkin --help`` and ``symkin robots``
    start without them. With no command in ``argv`` (or ``argv=None`` and no ``sys.argv``-style
    hint), every subcommand is built, as the documentation tests need."""
    from .version import __version__
    parser = ArgumentParser(prog="symkin", description="Symbolic kinematics and dynamics of robot arms.")
    parser.add_argument("--version", action="version", version=f"symkin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    wanted = _command_in(argv) if argv is not None else None
    for name, help_text in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if argv is None or name == wanted:
            module = importlib.import_module(f"symkin.commands.{name}")
            module.add_args(p)
            p.set_defaults(_run=module.run)
            parser.command_parser = p      # its options, for "did you mean" on an unrecognized one
    return parser


def _command_in(argv):
    """The subcommand ``argv`` names: its first word that is not an option (``None`` if there is none)."""
    for token in argv:
        if token == "--":
            return None
        if not token.startswith("-"):
            return token
    return None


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
    from .io import load
    return load(args.robot, base=getattr(args, "base", None), tip=getattr(args, "tip", None),
                lock=_assignments(getattr(args, "lock", []), "--lock", numeric=True) or None,
                drop_below_tip=getattr(args, "drop_below_tip", False),
                xacro_args=_assignments(getattr(args, "xacro_arg", []), "--xacro-arg") or None,
                xacro_env=tuple(getattr(args, "xacro_env", []) or ()),
                xacro_packages=_assignments(getattr(args, "xacro_package", []), "--xacro-package") or None,
                trust_xacro=getattr(args, "trust_xacro", False),
                floating_base=getattr(args, "floating_base", False),
                contacts=getattr(args, "contact", None) or None, actuated=getattr(args, "actuated", None),
                ignore_constraints=getattr(args, "ignore_constraints", False))


def _assignments(items, option, numeric=False):
    """``["a=1", ...]`` -> ``{"a": 1.0}`` (``numeric``) or ``{"a": "1"}``; one error line for a bad item."""
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UserError(f"{option} {item!r}: expected NAME=VALUE")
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


_NEGATIVE = re.compile(r"^-(\d|\.\d)")


def join_negative_values(argv):
    """``--q -1.0,0.5`` -> ``--q=-1.0,0.5``: argparse would read the value as an option."""
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok.startswith("--") and "=" not in tok and i + 1 < len(argv) and _NEGATIVE.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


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
        from .output import check_replaceable
        check_replaceable(path, kind, force=force, option=option)
    return path


def write_output(path: str, kind: str, write, *, force: bool = False, option: str = "--out") -> None:
    """Every file a command writes goes through here: ``write(tmp_path)`` fills a temporary file that
    :func:`symkin.output.write_file` renames over ``path`` (never following a link there), replacing
    an existing file only when it is an earlier ``symkin KIND`` output or with ``force``; an OSError
    (a full disk, a read-only folder) is one ``error:`` line and nothing is left behind."""
    from .output import write_file
    with writing(path, option):
        write_file(path, kind, write, force=force, option=option)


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


def main(argv=None) -> int:
    from .errors import InputError, SpecError
    argv = join_negative_values(sys.argv[1:] if argv is None else list(argv))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            # one "warning: ..." line per warning (catch_warnings restores showwarning afterwards)
            warnings.showwarning = lambda message, *rest, **kw: print(f"warning: {message}", file=sys.stderr)
            parser = build_parser(argv)
            args = parser.parse_args(argv)
            if not getattr(args, "_run", None):
                parser.print_help()
                return 2
            rc = int(args._run(args) or 0)
            sys.stdout.flush()          # a full disk on stdout fails here, inside the error handling
            return rc
    except (UserError, SpecError, InputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _drop_stdout()
        return 0
    except OSError as exc:     # the environment, not the input: a full disk, a closed stdout, ...
        try:
            sys.stdout.flush()
            where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        except OSError:
            _drop_stdout()
            where = " (standard output)"
        print(f"error: cannot write the output{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug, not bad input: still one line, unless debugging
        if os.environ.get("SYMKIN_DEBUG"):
            raise
        print(f"error: internal error: {type(exc).__name__}: {exc} (set SYMKIN_DEBUG=1 for the traceback)",
              file=sys.stderr)
        return 2


def _drop_stdout():
    """Point stdout at /dev/null, so that the interpreter's last flush of what could not be written
    does not fail again (and print a second, Python-made error) at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):   # stdout without a file descriptor (tests)
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
