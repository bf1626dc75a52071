"""The document model of a derivation: headings, paragraphs, equations, tables.

A :class:`Document` holds blocks; each output format has its renderer (:mod:`.text`, :mod:`.latex`,
:mod:`.markdown`, :mod:`.json_out`), and :func:`symkin.report.render` picks one by name."""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..sympy_helpers import as_expr


class Elided(sp.Symbol):
    """A matrix entry too long to print: prints as ``⋯`` / ``\\cdots``."""

    def __new__(cls, name="elided"):
        return super().__new__(cls, name)

    def _symkin_text(self, printer):
        return "⋯"

    def _symkin_latex(self, printer):
        return r"\cdots"


@dataclass
class Math:
    """Math given in both forms, e.g. ``Math("T_0^2", "T_0^{2}")``."""
    text: str
    latex: str


@dataclass
class Terms:
    """A sum printed in the given order: ``[(coefficient, variable or None), ...]``
    (``M_11 q̈_1 + M_12 q̈_2 + ...``, the way a textbook writes the equations of motion)."""
    items: list
    half: bool = False        # printed as ½ (...): a kinetic energy, ½ q̇ᵀ M q̇

    def pieces(self, printer_fn, mul: str, paren=("(", ")"), order=None):
        """The printed terms, the first with its sign (``-M_11 q̈_1``), the others with theirs
        (`` + M_12 q̈_2``); a sum without a variable is spread into its own terms."""
        out = []
        for coef, var in self.items:
            coef = as_expr(coef)
            if coef == 0:
                continue
            parts = [coef] if var is not None or not coef.is_Add else (order or list)(sp.Add.make_args(coef))
            for c in parts:
                neg = c.could_extract_minus_sign() and not c.is_Add
                c = -c if neg else c
                if var is None:
                    body = printer_fn(c)
                elif c == 1:
                    body = printer_fn(var)
                else:
                    body = printer_fn(c)
                    if c.is_Add:
                        body = paren[0] + body + paren[1]
                    body += mul + printer_fn(var)
                out.append((("-" if neg else "") if not out else (" - " if neg else " + ")) + body)
        if self.half and out:
            latex = paren[0] != "("
            out[0] = (r"\tfrac{1}{2}\bigl(" if latex else "½ (") + out[0]
            out[-1] += r"\bigr)" if latex else ")"
        return out or ["0"]

    def render(self, printer_fn, mul: str, paren=("(", ")"), order=None):
        return "".join(self.pieces(printer_fn, mul, paren, order))


@dataclass
class Heading:
    text: str
    level: int = 2


@dataclass
class Para:
    parts: list


@dataclass
class Equation:
    """``lhs = rhs``; ``rhs`` is a SymPy expression or matrix, a :class:`Math`, or a list of those
    (a chain ``lhs = r1 = r2``). ``key`` names the expression in the JSON output (``M_11``)."""
    lhs: Math
    rhs: object
    note: str = ""
    key: str = ""


@dataclass
class Elements:
    """Equations one per line (a matrix element by element): one ``align*`` in LaTeX, so that they
    break across pages; a long element is broken before a ``+``/``-`` into several lines."""
    items: list           # of Equation, each with a scalar right-hand side


@dataclass
class ConstantTable:
    """The named constants: ``rows`` of ``(symbol, definition, value or None)``."""
    rows: list


@dataclass
class Table:
    header: list          # Math or str per column
    rows: list            # lists of cells: SymPy objects, Math or str


@dataclass
class Bullets:
    items: list           # each a list of parts, as in Para


@dataclass
class Legend:
    """Placeholder: the shorthand the rest of the document used, filled in when rendering."""


@dataclass
class Document:
    """Blocks to print, and ``data``: what the JSON output adds to the printed expressions (the full
    quantities, the parameters, the named constants)."""
    title: str
    blocks: list = field(default_factory=list)
    data: dict = field(default_factory=dict)

    def add(self, *blocks):
        self.blocks.extend(blocks)
        return self
