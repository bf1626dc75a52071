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

from .errors import UserError  # noqa: F401  (symkin.cli.UserError)

COMMANDS = {
    "robots": "list the built-in robots: name, convention, dof",
    "eval": "numeric value of one quantity (fk, jacobian, M, C, g, tau, qdd)",
    "derive": "the symbolic equations, textbook style",
    "export": "generated code: C, a NumPy-only Python module, CasADi functions",
    "ik": "inverse kinematics",
    "draw": "draw the arm at a configuration (PNG)",
    "check": "check the model's identities (R Rᵀ = I, J q̇ = d/dt FK, M SPD, Ṁ − 2C skew, ...) at random states",
    "excite": "an excitation trajectory for identification (Fourier series, minimum cond(Y_b))",
    "identify": "identify the dynamic parameters from measured positions and torques (CSV)",
}




class ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print usage and exit; we raise instead
        raise UserError(f"{self.prog}: {message}")


def build_parser():
    from .version import __version__
    parser = ArgumentParser(prog="symkin", description="Symbolic kinematics and dynamics of robot arms.")
    parser.add_argument("--version", action="version", version=f"symkin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    for name, help_text in COMMANDS.items():
        try:
            module = importlib.import_module(f"symkin.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"symkin.commands.{name}":
                raise
            continue
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_args(p)
        p.set_defaults(_run=module.run)
    return parser


def add_robot_args(p, chain_options=True):
    """The ROBOT argument and, for URDFs, --base/--tip."""
    p.add_argument("robot", metavar="ROBOT", help="built-in name, .yaml/.yml spec, or .urdf file")
    if chain_options:
        p.add_argument("--base", default=None, help="URDF: the link the chain starts at (default: root)")
        p.add_argument("--tip", default=None, help="URDF: the link the chain ends at (default: the single leaf)")


def load_robot(args):
    from .io import load
    return load(args.robot, base=getattr(args, "base", None), tip=getattr(args, "tip", None))


def parse_numbers(text, name):
    """``"0.1,0.2,-1e-3"`` -> list of floats (no eval)."""
    if text is None:
        return None
    items = [t.strip() for t in str(text).split(",")]
    if items == [""]:
        return []
    out = []
    for t in items:
        try:
            out.append(float(t))
        except ValueError:
            raise UserError(f"--{name}: {t!r} is not a number (give comma-separated numbers)") from None
    return out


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
            raise UserError(f"--param {item!r}: expected NAME=VALUE")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise UserError(f"--param {item!r}: {value!r} is not a number") from None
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


def check_output_file(path: str, option: str = "--out") -> str:
    """A file path symkin may write: its directory exists, and it is not itself a directory."""
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise UserError(f"{option}: directory {directory!r} does not exist")
    if os.path.isdir(path):
        raise UserError(f"{option} {path!r}: is a directory; give a file name")
    if not os.access(directory, os.W_OK):
        raise UserError(f"{option} {path!r}: the directory {directory!r} is not writable")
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
            parser = build_parser()
            args = parser.parse_args(argv)
            if not getattr(args, "_run", None):
                parser.print_help()
                return 2
            return int(args._run(args) or 0)
    except (UserError, SpecError, InputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # a bug, not bad input: still one line, unless debugging
        if os.environ.get("SYMKIN_DEBUG"):
            raise
        print(f"error: internal error: {type(exc).__name__}: {exc} (set SYMKIN_DEBUG=1 for the traceback)",
              file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
