"""One ``--verbose`` / ``--quiet`` policy for every command (docs/cli.md, "What commands say").

* stdout holds the result only (numbers, a report, JSON).
* stderr, by default: ``wrote FILE`` for every file written, one progress line for a step that runs
  past a second (``deriving M(q) … 4.1 s``, ``excite: optimising … 10.7 s``: on a terminal opened
  after a second and closed with the time; in a log written whole when the step ends, and not at all
  for a step that fails), one summary line of a solver, warnings, errors.
* ``--quiet``: the result and the errors (and warnings) only: no ``wrote``, progress or summary lines.
* ``--verbose``: also a progress line for every slow step however quick it was (opened when it
  starts, closed with its time), and the solver libraries' own output (IPOPT iterations, CasADi).

``main`` calls :func:`configure` with the parsed options before the command runs.
"""
from __future__ import annotations

import contextlib
import sys

QUIET, NORMAL, VERBOSE = 0, 1, 2
_level = NORMAL


def add_args(p):
    g = p.add_argument_group("what the command says on stderr")
    x = g.add_mutually_exclusive_group()
    x.add_argument("--verbose", action="store_true",
                   help="progress lines for every slow step and the solver libraries' output")
    x.add_argument("--quiet", action="store_true", help="only the result, warnings and errors: no progress "
                                                        "or 'wrote' lines")


def configure(args) -> None:
    global _level
    _level = QUIET if getattr(args, "quiet", False) else VERBOSE if getattr(args, "verbose", False) else NORMAL


def quiet() -> bool:
    return _level == QUIET


def verbose() -> bool:
    return _level == VERBOSE


def say(message: str) -> None:
    """A line on stderr (a summary, ``wrote``), unless ``--quiet``."""
    if _level > QUIET:
        print(message, file=sys.stderr, flush=True)


def wrote(path, what: str | None = None) -> None:
    """``wrote PATH (what)`` on stderr, unless ``--quiet``."""
    say(f"wrote {path}" + (f" ({what})" if what else ""))


def detail(message: str) -> None:
    """A line on stderr with ``--verbose`` only."""
    if _level == VERBOSE:
        print(message, file=sys.stderr, flush=True)


def progress(prefix: str = ""):
    """The :class:`~symkin.commands.progress.Progress` of this policy (``with step(title): ...``): a line
    once a step runs past 1 s; with ``--verbose`` for every step; ``None`` with ``--quiet``."""
    if _level == QUIET:
        return None
    from .progress import Progress
    live = bool(getattr(sys.stderr, "isatty", lambda: False)())
    return Progress(sys.stderr, threshold=0.0 if _level == VERBOSE else 1.0, prefix=prefix, live=live)


@contextlib.contextmanager
def step(title: str):
    """``with step("excite: optimising the trajectory"): ...``: one progress line (see :func:`progress`)."""
    p = progress()
    if p is None:
        yield
        return
    with p(title):
        yield
