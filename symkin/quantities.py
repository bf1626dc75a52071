"""The one table of quantities symkin computes, and what their CasADi builders share.

Each quantity is registered once, with :func:`builder`, as a :class:`Quantity`: its name, inputs,
kind of value, one-line summary and options. ``symkin eval`` (its choices and input checks), the
export catalog (shapes and the documentation of generated functions) and the docs tables
(:func:`quantity_table`) are all read from :data:`QUANTITIES`. The builders live with their
algorithms (:mod:`symkin.kinematics.builders`, :mod:`symkin.dynamics.builders`);
:mod:`symkin.functions` imports them all and builds ``robot.function(name)``.

Every function takes ``q`` first, then (as the quantity needs) ``qd``, ``qdd`` / ``tau``, and, when
the robot has parameters without a value, a last input ``p`` with those parameters in spec order
(``robot.free_parameters``).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

import casadi as ca

from . import kinematics as kin
from .engines import CASADI


@dataclass(frozen=True)
class Quantity:
    """One quantity symkin computes: how to build its CasADi Function and how to present it.

    ``inputs`` are the function's inputs in order (``q``, ``qd``, ``qdd``, ``tau``, ``wrench``; the
    free parameters ``p`` come last when the robot has any); ``kind`` is ``matrix``, ``vector``
    (1-D in NumPy) or ``scalar``; ``options`` the keyword options the builder takes (``frame``,
    ``link``, ``friction``, ``method``, ``convention``); ``kinematic``: depends on the kinematic
    parameters only; ``evaluable``: offered by ``symkin eval``.
    """
    name: str
    build: Callable
    inputs: tuple
    kind: str
    summary: str
    options: frozenset = frozenset()
    kinematic: bool = False
    evaluable: bool = True

    @property
    def vector(self) -> bool:
        return self.kind != "matrix"


#: every quantity, in registration order (kinematics, then dynamics)
QUANTITIES: dict[str, Quantity] = {}
#: the builders by name (``QUANTITIES[name].build``)
BUILDERS: dict[str, Callable] = {}
KINDS = ("matrix", "vector", "scalar")


def builder(name, *, inputs, kind, summary, options=(), kinematic=False, evaluable=True):
    """Register the builder of quantity ``name`` (see :class:`Quantity`)."""
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: pick one of {KINDS}")

    def deco(fn):
        QUANTITIES[name] = Quantity(name, fn, tuple(inputs), kind, summary, frozenset(options), kinematic, evaluable)
        BUILDERS[name] = fn
        return fn
    return deco


#: the quantities every robot has (listed first)
CORE = ("fk", "jacobian", "M", "C", "g", "tau", "qdd")


def evaluable() -> list[str]:
    """The names ``symkin eval`` offers: the core ones, then the rest in registration order."""
    rest = [q.name for q in QUANTITIES.values() if q.evaluable and q.name not in CORE]
    return [k for k in CORE if k in QUANTITIES] + rest


def quantity_table() -> str:
    """The Markdown table of the quantities (docs/cli.md carries it; a test keeps it current)."""
    rows = ["| quantity | inputs | value | options | |", "|---|---|---|---|---|"]
    for q in map(QUANTITIES.get, evaluable()):
        if q.evaluable:
            opts = ", ".join(f"--{o.replace('_', '-')}" for o in sorted(q.options) if o in CLI_OPTIONS)
            rows.append(f"| `{q.name}` | {', '.join(q.inputs)} | {q.kind} | {opts or '-'} | {q.summary} |")
    return "\n".join(rows) + "\n"


#: the options a user can give on the command line (the others are Python-only)
CLI_OPTIONS = {"frame", "link", "friction"}


class Symbols:
    """The SX inputs of one robot's functions."""

    def __init__(self, robot):
        n = robot.n
        self.q = ca.SX.sym("q", robot.nq)
        self.q1 = ca.SX.sym("q1", robot.nq)
        self.qd = ca.SX.sym("qd", n)
        self.qdd = ca.SX.sym("qdd", n)
        self.tau = ca.SX.sym("tau", n)
        free = robot.free_parameters
        self.p = ca.SX.sym("p", len(free))
        self.param_map = {s: self.p[i] for i, s in enumerate(free)}
        self.has_p = bool(free)

    def inputs(self, *names):
        args = [getattr(self, k) for k in names]
        if self.has_p:
            names = names + ("p",)
            args.append(self.p)
        return list(names), args


def chain_sx(robot):
    """The robot's chain in CasADi SX and its input symbols (cached)."""
    key = ("functions", "chain_sx")
    if key not in robot.memo:
        s = Symbols(robot)
        robot.memo[key] = (kin.compile_chain(robot, CASADI, s.param_map), s)
    return robot.memo[key]


def make(name, robot, s, in_names, out, out_name):
    names, args = s.inputs(*in_names)
    return ca.Function(f"{robot.name}_{name}", args, [out], names, [out_name])


def link_suffix(robot, link) -> str:
    """``""`` for the tool of a single-tip robot, else ``"_<link>"`` (as an identifier): function names
    ``NAME_fk``, ``NAME_fk_<link>``."""
    if link is None or robot.tips == [link]:
        return ""
    return "_" + re.sub(r"\W", "_", link)
