"""The plain-text (Unicode) rendering of a derivation document, for a terminal."""
from __future__ import annotations

import sympy as sp

from ..printing.printers import display_width, matrix_text, text
from . import layout
from .document import Math, Terms
from .renderer import Renderer, joint_legend, legend_bullets


class TextRenderer(Renderer):
    fmt = "text"

    def expr(self, e):
        if isinstance(e, Math):
            return e.text
        if isinstance(e, str):
            return e
        if isinstance(e, Terms):
            return e.render(lambda x: text(x, self.notation), " ", order=self.notation.order_terms)
        if isinstance(e, sp.MatrixBase) and e.rows > 1:
            return "\n" + matrix_text(e, self.notation)
        return text(e, self.notation)

    def parts(self, parts):
        return "".join(self.expr(p) for p in parts)

    def b_heading(self, b):
        line = "=" if b.level <= 1 else "-"
        return f"{b.text}\n{line * len(b.text)}"

    def b_para(self, b):
        return self.parts(b.parts)

    def b_bullets(self, b):
        return "\n".join("  - " + self.parts(it) for it in b.items)

    def b_equation(self, b):
        rhs = b.rhs if isinstance(b.rhs, list) else [b.rhs]
        if isinstance(rhs[-1], sp.MatrixBase) and rhs[-1].rows > 1:
            lhs = " = ".join([b.lhs.text] + [self.expr(r) for r in rhs[:-1]])
            s = matrix_text(rhs[-1], self.notation, lhs)
        else:
            head = b.lhs.text + "".join(" = " + self.expr(r) for r in rhs[:-1]) + " = "
            if len(rhs) > 1 and layout.text_columns(head + self.expr(rhs[-1])) > layout.TEXT_COLUMNS:
                pad = " " * len(b.lhs.text)
                s = "\n".join(self.broken((b.lhs.text if k == 0 else pad) + " = ", r) for k, r in enumerate(rhs))
            else:
                s = self.broken(head, rhs[-1])
        return s + (f"\n  ({b.note})" if b.note else "")

    def broken(self, head, e, tail=""):
        """``head + e + tail``, broken before a ``+``/``-`` when longer than a line."""
        if not isinstance(e, (sp.Basic, Terms)):
            return head + self.expr(e) + tail
        if not layout.surely_wider(e, columns=layout.TEXT_COLUMNS):   # else no need to print it whole
            one = head + self.expr(e) + tail
            if layout.text_columns(one) <= layout.TEXT_COLUMNS:
                return one
        pieces = self.pieces(e)
        if tail:
            pieces.append((tail, tail))
        indent = min(layout.text_columns(head), 24)
        lines = layout.pack(pieces, layout.text_columns, layout.TEXT_COLUMNS - indent, which=0)
        return head + ("\n" + " " * indent).join(lines)

    def pieces(self, e):
        pt = lambda x: text(x, self.notation)             # noqa: E731
        if isinstance(e, Terms):
            p = e.pieces(pt, " ", order=self.notation.order_terms)
            return list(zip(p, p))
        return layout.tokens(e, pt, order=self.notation.order_terms, terms=self.notation.sum_terms)

    def b_elements(self, b):
        return "\n".join(self.b_equation(e) for e in b.items)

    def b_constanttable(self, b):
        lines = []
        for sym, definition, value in b.rows:
            tail = "" if value is None else " = " + text(value, self.notation)
            lines.append(self.broken(text(sym, self.notation) + " = ", definition, tail))
        return "\n".join(lines)

    def b_table(self, b):
        cells = [[self.expr(h) for h in b.header]] + [[self.expr(c) for c in row] for row in b.rows]
        widths = [max(display_width(r[j]) for r in cells) for j in range(len(cells[0]))]
        lines = []
        for k, r in enumerate(cells):
            lines.append("  ".join(c + " " * (widths[j] - display_width(c)) for j, c in enumerate(r)).rstrip())
            if k == 0:
                lines.append("  ".join("-" * w for w in widths))
        return "\n".join(lines)

    def legend(self):
        items = legend_bullets(self.notation, "text")
        joints = joint_legend(self.notation, "text")
        if not items and not joints:
            return ""
        lines = ["Notation", "--------"]
        lines += [f"  {jn.text()} = {name} (joint {jn.index})" for jn, name in joints]
        line = ""
        for it in items:                  # wrapped at about 100 columns
            if line and display_width(line) + display_width(it) > 100:
                lines.append("  " + line.rstrip(", "))
                line = ""
            line += it + ",  "
        if line:
            lines.append("  " + line.rstrip(", "))
        return "\n".join(lines)

    def wrap(self, doc, blocks):
        title = f"{doc.title}\n{'=' * len(doc.title)}"
        return "\n\n".join([title] + blocks) + "\n"
