"""The Markdown rendering of a derivation document (GitHub / MathJax math)."""
from __future__ import annotations

from ..escaping import markdown_code, markdown_text, visible
from ..printing.printers import latex
from .document import Heading
from .latex import LatexRenderer
from .renderer import joint_legend, legend_bullets


def _md_escape(s: str) -> str:
    """Markdown-escape plain text (:func:`symkin.escaping.markdown_text`: no raw HTML, links or line
    breaks), keeping balanced `code` spans as they are (HTML inside a code span is text)."""
    s = visible(s)
    pieces = s.split("`")
    if len(pieces) % 2 == 0:          # unbalanced: escape everything
        return markdown_text(s)
    return "`".join(p if k % 2 else markdown_text(p) for k, p in enumerate(pieces))



class MarkdownRenderer(LatexRenderer):
    """GitHub / MathJax Markdown: ``$...$`` inline, ``$$ ... $$`` display math."""
    fmt = "markdown"

    def escape(self, s):
        return _md_escape(s)

    def b_heading(self, b):
        return "#" * (b.level + 1) + " " + self.escape(b.text)

    def b_bullets(self, b):
        return "\n".join("- " + self.parts(it) for it in b.items)

    def display(self, body):
        return "$$\n" + body + "\n$$"

    def aligned(self, rows):
        return "$$\n\\begin{aligned}\n" + " \\\\\n".join(rows) + "\n\\end{aligned}\n$$"

    def b_elements(self, b):
        return "\n\n".join(self.b_equation(e) for e in b.items)

    def b_constanttable(self, b):
        lines = ["| constant | definition | value |", "|---|---|---|"]
        for sym, definition, value in b.rows:
            v = "" if value is None else "$" + latex(value, self.notation) + "$"
            lines.append("| $%s$ | $%s$ | %s |" % (latex(sym, self.notation), latex(definition, self.notation), v))
        return "\n".join(lines)

    def matrix(self, M):
        # one line per matrix: MathJax in GitHub Markdown does not like blank-ish line breaks
        rows = [" & ".join(latex(M[i, j], self.notation) for j in range(M.cols)) for i in range(M.rows)]
        return "\\begin{bmatrix} " + " \\\\ ".join(rows) + " \\end{bmatrix}"

    def b_table(self, b):
        head = "| " + " | ".join(self.text_part(h) for h in b.header) + " |"
        sep = "|" + "|".join("---" for _ in b.header) + "|"
        rows = ["| " + " | ".join(self.text_part(c) for c in row) + " |" for row in b.rows]
        return "\n".join([head, sep] + rows)

    def legend(self):
        items = legend_bullets(self.notation, "latex")
        joints = joint_legend(self.notation, "latex")
        if not items and not joints:
            return ""
        lines = [self.b_heading(Heading("Notation", 2)), ""]
        lines += ["- $%s$ = %s (joint %d)" % (jn.latex(), markdown_code(name), jn.index) for jn, name in joints]
        if items:
            lines.append("- " + ", ".join("$" + it + "$" for it in items))
        return "\n".join(lines)

    def wrap(self, doc, blocks):
        return "# " + self.escape(doc.title) + "\n\n" + "\n\n".join(blocks) + "\n"
