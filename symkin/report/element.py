"""``symkin derive ROBOT --element M_11``: one matrix element on its own (a slide's formula).

The element is taken from the quantity its section prints (``M``, ``C``, ``g``, ``J``, ``T``), with
the document's header, the shorthand legend and the named constants it uses (``K_1 = ...``)."""
from __future__ import annotations

import re
from dataclasses import dataclass

import sympy as sp

from ..errors import UserError
from .derivation import Result
from .document import ConstantTable, Document, Equation, Legend, Math, Para

#: element name -> (section, rows, columns, is it a column vector)
QUANTITIES = {"M": ("M", "n", "n"), "C": ("C", "n", "n"), "g": ("g", "n", 1), "J": ("J", 6, "n"),
              "T": ("T", 4, 4)}
_PATTERN = re.compile(r"^([A-Za-z]+)_\{?(\d+)(?:,?(\d+))?\}?$")


@dataclass(frozen=True)
class ElementSpec:
    name: str
    row: int       # 0-based
    col: int       # 0-based
    section: str
    text: str


def parse_element(spec: str, n: int) -> ElementSpec:
    """``M_11`` -> row 0, column 0 of ``M``; ``M_1,10`` from 10 joints on; ``g_2`` (a vector)."""
    m = _PATTERN.match(spec.strip())
    name = m.group(1) if m else None
    if not m or name not in QUANTITIES:
        raise UserError(f"--element {spec!r}: give a quantity and its indices, e.g. M_11, C_12, g_2, J_31, T_14 "
                        f"(quantities: {', '.join(QUANTITIES)})")
    section, rows, cols = QUANTITIES[name]
    rows, cols = (n if x == "n" else x for x in (rows, cols))
    digits = m.group(2) + (m.group(3) or "")
    if cols == 1:
        i, j = int(m.group(2)) if m.group(3) is None else -1, 1
    elif m.group(3) is not None and "," in spec:
        i, j = int(m.group(2)), int(m.group(3))
    elif len(digits) == 2:
        i, j = int(digits[0]), int(digits[1])
    else:
        raise UserError(f"--element {spec!r}: write the row and column as {name}_ij, or {name}_i,j from 10 on")
    if not (1 <= i <= rows and 1 <= j <= cols):
        raise UserError(f"--element {spec!r}: {name} is {rows} x {cols}" if cols > 1 else
                        f"--element {spec!r}: {name} has {rows} elements")
    sub = f"{i}" if cols == 1 else (f"{i},{j}" if n >= 10 else f"{i}{j}")
    return ElementSpec(name, i - 1, j - 1, section, f"{name}_{sub}")


def select_element(result: Result, e: ElementSpec) -> Result:
    """A document with the header of ``result`` and the one element (and the named constants it uses)."""
    doc = result.document
    q = doc.data["quantities"].get(e.name)
    if q is None:
        raise UserError(f"--element {e.text}: {e.name} was not derived (over the size budget; raise --budget, or "
                        f"see symkin export)")
    value = q[e.row, e.col] if isinstance(q, sp.MatrixBase) else q[e.row]
    head = []
    for b in doc.blocks:
        head.append(b)
        if isinstance(b, Legend):
            break
    sub = e.text.split("_", 1)[1]
    lhs = Math(e.text, "%s_{%s}" % (e.name, sub))
    out = Document(doc.title, head, dict(doc.data))
    out.add(Equation(lhs, value, key=e.text))
    rows = [c for c in doc.data.get("constants", []) if c[0] in sp.sympify(value).free_symbols]
    if rows:
        out.add(Para(["with the named constants:"]), ConstantTable(rows))
    out.data["constants"] = rows
    out.data["equations"] = [(e.text, value)]
    out.data["quantities"] = {e.text: value}
    return Result(out, result.notation)
