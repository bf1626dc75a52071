"""The one table of quantities symkin computes. CasADi-free: a table, not an algorithm.

Each quantity is declared once, on its builder, with :func:`builder`: its name, inputs, kind of
value, one-line summary, the builder's options, and what the command line offers of it. Everything
else is read from :data:`QUANTITIES`:

* ``symkin eval``: its choices (:func:`evaluable`), the options each quantity takes
  (:meth:`Quantity.eval_options`; the others are refused), the help of ``--frame``, ``--link``,
  ``--no-friction`` (:func:`users_of`), the input checks of :func:`symkin.functions.evaluate`;
* ``symkin export``: the names ``--functions`` accepts (:func:`exportable`, plus the IK fragments of
  :mod:`symkin.codegen.catalog`), the shapes and the documentation of each generated function;
* the docs: the table in docs/cli.md (:func:`quantity_table`, kept current by a test).

The builders live with their algorithms (:mod:`symkin.kinematics.builders`,
:mod:`symkin.dynamics.builders`, ...); :mod:`symkin.functions` imports them all, so the table is
complete wherever that module is imported; a builder that replaces a quantity's own for some robots
(the ``qdd`` of a closed loop) is declared with :func:`variant`. Adding a quantity is one decorated builder::

    @builder("com", inputs=("q",), kind="vector", kinematic=False,
             summary="p_com(q): the centre of mass of the whole robot in the world frame")
    def _com(robot, chain, s):
        return make("com", robot, s, ("q",), ..., "p_com")

and one test of its value against an independent reference (docs/architecture.md).

Every function takes ``q`` first, then (as the quantity needs) ``qd``, ``qdd`` / ``tau``, and, when
the robot has parameters without a value, a last input ``p`` with those parameters in spec order
(``robot.free_parameters``).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

from .errors import InputError
from .suggest import QUANTITY_ALIASES, did_you_mean

#: the kinds of value: ``matrix`` (2-D in NumPy), ``vector`` (1-D), ``scalar`` (a float)
KINDS = ("matrix", "vector", "scalar")
#: the builder options that ``symkin eval`` and ``symkin export`` expose (``method`` and
#: ``convention`` are Python-only), and the command-line flag of each
CLI_FLAGS = {"frame": "frame", "link": "link", "friction": "no_friction"}
#: what ``symkin eval`` does with a value after the function (``fk --point``)
EXTRAS = ("point",)


@dataclass(frozen=True)
class Quantity:
    """One quantity symkin computes: how to build its CasADi Function and how to present it.

    ``inputs`` are the function's inputs in order (``q``, ``qd``, ``qdd``, ``tau``, ``wrench``; the
    free parameters ``p`` come last when the robot has any); ``kind`` is one of :data:`KINDS`;
    ``options`` the keyword options the builder takes (``frame``, ``link``, ``friction``, ``method``,
    ``convention``); ``extras`` what ``symkin eval`` applies to the value (:data:`EXTRAS`);
    ``kinematic``: depends on the kinematic parameters only; ``evaluable``: offered by
    ``symkin eval``; ``exportable``: accepted by ``symkin export --functions``.
    """
    name: str
    build: Callable
    inputs: tuple
    kind: str
    summary: str
    options: frozenset = frozenset()
    kinematic: bool = False
    evaluable: bool = True
    exportable: bool = True
    extras: tuple = ()

    @property
    def vector(self) -> bool:
        return self.kind != "matrix"

    def builder_for(self, robot) -> Callable:
        """The builder of this quantity for ``robot``: the first :func:`variant` whose condition
        holds (the constrained ``qdd`` of a closed loop), else :attr:`build`."""
        return next((fn for when, fn in VARIANTS.get(self.name, ()) if when(robot)), self.build)

    def eval_options(self) -> set:
        """The options of ``symkin eval`` this quantity reads (its inputs after ``q``, the flags of its
        builder options, its extras); ``symkin eval`` refuses the others."""
        used = {k for k in self.inputs if k != "q"}
        used |= {flag for opt, flag in CLI_FLAGS.items() if opt in self.options}
        return used | set(self.extras)


#: every quantity, in registration order (which depends on what was imported first: listings use
#: :data:`MODULE_ORDER`)
QUANTITIES: dict[str, Quantity] = {}
#: the builders that replace a quantity's own for some robots: ``{name: [(when, fn), ...]}`` (:func:`variant`)
VARIANTS: dict[str, list] = {}
#: the order of the builder modules in every listing (set by :mod:`symkin.functions`, which imports
#: them all); a quantity declared elsewhere comes after them. Within a module: declaration order.
MODULE_ORDER: list = []


def builder(name, *, inputs, kind, summary, options=(), kinematic=False, evaluable=True, exportable=True,
            extras=()):
    """Declare quantity ``name`` on its CasADi builder ``fn(robot, chain, s, **options)`` (see :class:`Quantity`)."""
    if kind not in KINDS:
        raise ValueError(f"quantity {name!r}: kind {kind!r}; pick one of {KINDS}")
    unknown = set(extras) - set(EXTRAS)
    if unknown:
        raise ValueError(f"quantity {name!r}: unknown extras {sorted(unknown)}; pick from {EXTRAS}")

    def deco(fn):
        if name in QUANTITIES and QUANTITIES[name].build is not fn:
            raise ValueError(f"quantity {name!r} is declared twice")
        QUANTITIES[name] = Quantity(name, fn, tuple(inputs), kind, summary, frozenset(options), kinematic,
                                    evaluable, exportable, tuple(extras))
        return fn
    return deco


def variant(name, *, when):
    """Declare ``fn(robot, chain, s, **options)`` the builder of quantity ``name`` for the robots where
    ``when(robot)`` holds, with the quantity's own inputs, kind and options: the constrained ``qdd``
    is declared with the constraints (:mod:`symkin.constraints.builders`), and the dynamics' builder
    knows nothing of it."""
    def deco(fn):
        entries = VARIANTS.setdefault(name, [])
        if fn not in [f for _, f in entries]:
            entries.append((when, fn))
        return fn
    return deco


#: the quantities every robot has (listed first; the default of ``symkin export --functions``)
CORE = ("fk", "jacobian", "M", "C", "g", "tau", "qdd")


def _rank(q: Quantity) -> int:
    module = q.build.__module__
    return MODULE_ORDER.index(module) if module in MODULE_ORDER else len(MODULE_ORDER)


def _ordered(keep) -> list[str]:
    rest = [q.name for q in sorted(QUANTITIES.values(), key=_rank) if keep(q) and q.name not in CORE]
    return [k for k in CORE if k in QUANTITIES and keep(QUANTITIES[k])] + rest


def evaluable() -> list[str]:
    """The names ``symkin eval`` offers: the core ones, then the rest in registration order."""
    return _ordered(lambda q: q.evaluable)


def exportable() -> list[str]:
    """The quantities ``symkin export --functions`` accepts, in the same order."""
    return _ordered(lambda q: q.exportable)


def evaluable_quantity(name: str) -> Quantity:
    """The :class:`Quantity` ``symkin eval`` / ``robot.evaluate`` computes under ``name``, or an
    :class:`~symkin.errors.InputError` listing the choices."""
    names = evaluable()
    if name not in names:
        raise InputError(f"unknown quantity {name!r}{did_you_mean(name, names, QUANTITY_ALIASES)} "
                         f"(quantities: {', '.join(names)})")
    return QUANTITIES[name]


def users_of(option: str) -> list[str]:
    """The evaluable quantities that read ``symkin eval``'s ``option`` (``frame``, ``link``, ``no_friction``, ``point``)."""
    return [k for k in evaluable() if option in QUANTITIES[k].eval_options()]


def quantity_table() -> str:
    """The Markdown table of the quantities (docs/cli.md carries it; a test keeps it current)."""
    rows = ["| quantity | inputs | value | options | export | |", "|---|---|---|---|---|---|"]
    for q in map(QUANTITIES.get, evaluable()):
        opts = ", ".join("--" + o.replace("_", "-") for o in sorted(q.eval_options() - set(q.inputs)))
        rows.append(f"| `{q.name}` | {', '.join(q.inputs)} | {q.kind} | {opts or '-'} | "
                    f"{'yes' if q.exportable else '-'} | {q.summary} |")
    return "\n".join(rows) + "\n"


def link_suffix(robot, link) -> str:
    """``""`` for the tool of a single-tip robot, else ``"_<link>"`` (as an identifier): function names
    ``NAME_fk``, ``NAME_fk_<link>``. Every character outside ``[A-Za-z0-9]`` becomes ``_`` and runs of
    ``_`` one ``_``: CasADi refuses a function name with consecutive underscores (example-robot-data's
    Iris, Borinot and Hextilt name their links ``iris__base_link``), and C reserves ``__``."""
    if link is None or robot.tips == [link]:
        return ""
    return "_" + (re.sub(r"_+", "_", re.sub(r"[^0-9A-Za-z]", "_", link)).strip("_") or "link")
