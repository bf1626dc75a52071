"""The sections of ``symkin derive``: a small registry, so that adding one is a few lines.

A :class:`Section` is one quantity (``--section M``); a *group* is a command-line flag that selects
several (``--dynamics`` = inertia, M, C, g, friction, eom). The derivation runs the sections
asked for in registry order, each with a progress line (``deriving M(q) … 4.1 s``), and their
builders add blocks to the document and quantities to its data::

    from symkin.report import sections

    def build_ik(d):                       # d: the Derivation (robot, notation, options, helpers)
        d.heading("Closed-form inverse kinematics")
        ...

    sections.add_group("ik", "the closed-form inverse kinematics")      # gives the --ik flag
    sections.register(sections.Section("ik", "the inverse kinematics", build_ik, group="ik"))

The built-in sections register themselves in :mod:`symkin.report.kinematic_sections` and
:mod:`symkin.report.dynamic_sections` (imported by :mod:`symkin.report.derivation`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Section:
    """``name`` for ``--section``; ``title`` for the progress line (``deriving <title>``);
    ``build(derivation)`` adds its blocks; ``group``: the flag that selects it with others."""
    name: str
    title: str
    build: Callable
    group: str
    aliases: tuple = ()
    default: bool = True      # printed when no section is named (the closed-form IK is asked for)


SECTIONS: dict[str, Section] = {}
GROUPS: dict[str, str] = {}           # group name -> help text of its flag (--fk, --jacobian, ...)


def add_group(name: str, help_text: str):
    """A group (and the command-line flag ``--NAME``); sections join it with ``group=NAME``."""
    GROUPS.setdefault(name, help_text)


def register(section: Section, before: str | None = None):
    """Add ``section`` (after the others, or before the section named ``before``)."""
    if section.group not in GROUPS:
        raise ValueError(f"section {section.name!r}: unknown group {section.group!r} (add_group first)")
    items = [(k, v) for k, v in SECTIONS.items() if k != section.name]
    at = next((i for i, (k, _) in enumerate(items) if k == before), len(items))
    items.insert(at, (section.name, section))
    SECTIONS.clear()
    SECTIONS.update(items)


def names() -> list[str]:
    """Every name ``--section`` accepts: the sections, their aliases and the groups."""
    out = list(SECTIONS)
    for s in SECTIONS.values():
        out += [a for a in s.aliases if a not in out]
    return out + [g for g in GROUPS if g not in out]


def resolve(requested) -> list[Section]:
    """The sections for names (section names, aliases or groups), in registry order; the default
    ones when ``requested`` is empty. Raises ``KeyError`` naming the first unknown name."""
    if not requested:
        return [s for s in SECTIONS.values() if s.default]
    wanted = set()
    for name in requested:
        hits = [s for s in SECTIONS.values() if name == s.name or name in s.aliases or name == s.group]
        if not hits:
            raise KeyError(name)
        wanted.update(s.name for s in hits)
    return [s for s in SECTIONS.values() if s.name in wanted]
