"""The ``symkin`` command line: ``main(argv=None)`` so tests call it in-process.

Each subcommand is a module in :mod:`symkin.commands` with ``add_args(parser)`` and
``run(args) -> int``; what they share (the ROBOT argument, numbers, output paths) is
:mod:`symkin.commands.options`. Bad input raises :class:`UserError` (or SpecError / InputError);
``main`` prints one ``error:`` line to stderr and returns 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import warnings

from .errors import UserError, brief  # noqa: F401  (symkin.cli.UserError)
# the subcommands' shared helpers, importable from here as before
from .commands.options import (add_robot_args, apply_params, check_finite_option, check_output_file,  # noqa: F401
                               check_output_path, integer_option, load_robot, number_option, parse_number,
                               parse_numbers, print_json, write_output, writing)

COMMANDS = {
    "robots": "list the built-in robots: name, convention, dof",
    "info": "what symkin models of a robot: joints, limits, frames, tips, locks, mimic joints, masses, nq/nv",
    "eval": "numeric value of one quantity (fk, jacobian, M, C, g, tau, qdd)",
    "derive": "the symbolic equations, textbook style",
    "export": "generated code: C, a NumPy-only Python module, CasADi functions",
    "ik": "inverse kinematics",
    "draw": "draw the arm at a configuration (PNG)",
    "traj": "a simple joint trajectory, rest to rest: quintic or trapezoidal velocity (CSV, plot)",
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
    start without them; and when ``argv`` names a known command, the parser has that subcommand alone
    (each subparser costs argparse some 0.2 ms, most of it gettext looking for translation files).
    With no command in ``argv``, or one that is not a command (the error lists the commands), every
    subcommand is there; with ``argv=None`` every subcommand is built, as the documentation tests need."""
    from .commands import verbosity
    from .version import __version__
    parser = ArgumentParser(prog="symkin", description="Symbolic kinematics and dynamics of robot arms.")
    parser.add_argument("--version", action="version", version=f"symkin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    wanted = _command_in(argv) if argv is not None else None
    for name, help_text in COMMANDS.items():
        if wanted in COMMANDS and name != wanted:
            continue        # argv names its command: the other subparsers would be read by nothing
        p = sub.add_parser(name, help=help_text, description=help_text)
        if argv is None or name == wanted:
            module = importlib.import_module(f"symkin.commands.{name}")
            module.add_args(p)
            verbosity.add_args(p)          # --verbose / --quiet: one policy for every command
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
            from .commands import verbosity
            verbosity.configure(args)
            rc = int(args._run(args) or 0)
            sys.stdout.flush()          # a full disk on stdout fails here, inside the error handling
            verbosity.finish(rc == 0)   # the held progress lines: written on success, dropped on failure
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
