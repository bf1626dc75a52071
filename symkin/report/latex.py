"""The LaTeX rendering of a derivation document: a complete document for pdflatex, or its body."""
from __future__ import annotations

import sympy as sp

from ..escaping import latex_char
from ..printing.notation import DDOT, DOT, GREEK
from ..printing.printers import latex, text
from . import layout
from .document import Heading, Math, Terms
from .renderer import Renderer, joint_legend, legend_bullets


_UNICODE_TEX = {v: "\\" + k for k, v in GREEK.items()}
_UNICODE_TEX.update({"⋯": r"\cdots", "×": r"\times", "−": "-", "ᵀ": "^{T}", "²": "^{2}", "√": r"\surd",
                     "Σ": r"\Sigma", "½": r"\tfrac{1}{2}", "∂": r"\partial", "∞": r"\infty", "·": r"\cdot",
                     "→": r"\to", "Ṁ": r"\dot{M}", "≤": r"\le", "≥": r"\ge", "≈": r"\approx"})


def latex_escape(s: str) -> str:
    """Plain text for LaTeX: special characters escaped, Unicode math (θ, ⋯, Ṁ) as inline math,
    `code` in typewriter."""
    if "`" in s:
        pieces = s.split("`")
        return "".join(r"\texttt{%s}" % _latex_escape(p) if k % 2 else _latex_escape(p)
                       for k, p in enumerate(pieces))
    return _latex_escape(s)


def _latex_escape(s: str) -> str:
    out = []
    i = 0
    while i < len(s):
        ch = s[i]
        nxt = s[i + 1] if i + 1 < len(s) else ""
        if nxt in (DOT, DDOT):
            base = _UNICODE_TEX.get(ch, ch)
            out.append("$\\%s{%s}$" % ("dot" if nxt == DOT else "ddot", base))
            i += 2
            continue
        if ch in _UNICODE_TEX:
            out.append("$%s$" % _UNICODE_TEX[ch])
        elif ch == "-" and nxt == "-":          # an option's "--" stays two hyphens (TeX makes -- a dash)
            out.append("-{}")
        else:
            out.append(latex_char(ch))          # specials, line breaks, other non-ASCII: symkin.escaping
        i += 1
    return "".join(out)


class LatexRenderer(Renderer):
    """A complete LaTeX document (``standalone=True``) or just its body."""
    fmt = "latex"

    def __init__(self, notation, standalone=True):
        super().__init__(notation)
        self.standalone = standalone

    def math(self, e):
        if isinstance(e, Math):
            return e.latex
        if isinstance(e, Terms):
            return e.render(lambda x: latex(x, self.notation), r"\,", (r"\left(", r"\right)"),
                            order=self.notation.order_terms)
        if isinstance(e, sp.MatrixBase):
            return self.matrix(e)
        return latex(e, self.notation)

    def matrix(self, M):
        rows = [" & ".join(latex(M[i, j], self.notation) for j in range(M.cols)) for i in range(M.rows)]
        return "\\begin{bmatrix}\n" + " \\\\\n".join(rows) + "\n\\end{bmatrix}"

    def text_part(self, p):
        if isinstance(p, str):
            return self.escape(p)
        if isinstance(p, sp.MatrixBase) and p.rows == 1:       # a row vector in a table or prose: [a, b, c]
            return "$[" + r",\ ".join(latex(x, self.notation) for x in p) + "]$"
        return "$" + self.math(p) + "$"

    def escape(self, s):
        return latex_escape(s)

    def parts(self, parts):
        """Text and inline math; adjacent math parts share one ``$...$`` (``$a$$b$`` would read as display math)."""
        out, math = [], []
        for p in list(parts) + [""]:
            if isinstance(p, str):
                if math:
                    out.append("$" + " ".join(math) + "$")
                    math = []
                out.append(self.escape(p))
            else:
                math.append(self.math(p))
        return "".join(out)

    def b_heading(self, b):
        cmd = {1: "section*", 2: "section*", 3: "subsection*"}.get(b.level, "paragraph*")
        return "\\%s{%s}" % (cmd, self.escape(b.text))

    def b_para(self, b):
        return self.parts(b.parts)

    def b_bullets(self, b):
        return "\\begin{itemize}\n" + "\n".join("\\item " + self.parts(it) for it in b.items) + "\n\\end{itemize}"

    def display(self, body):
        return "\\[\n" + body + "\n\\]"

    def aligned(self, rows):
        """``rows`` of ``lhs &= ...`` lines as one display that may break across pages."""
        return "\\begin{align*}\n" + " \\\\\n".join(rows) + "\n\\end{align*}"

    def align_rows(self, b):
        """The ``align*`` rows of one equation: ``lhs &= first line``, then ``&\\quad {}+ ...``; a long
        chain ``lhs = r_1 = r_2`` one member per row (``&= r_2``)."""
        rhs = b.rhs if isinstance(b.rhs, list) else [b.rhs]
        if len(rhs) > 1 and self.wider_than_line(b.lhs.text, rhs):
            rows = []
            for k, r in enumerate(rhs):
                rows += self.broken_rows((b.lhs.latex + " " if k == 0 else "") + "&= ", r, "")
            return rows
        head = b.lhs.latex + " &= " + "".join(self.math(r) + " = " for r in rhs[:-1])
        return self.broken_rows(head, rhs[-1], [b.lhs.text] + [self._text(r) for r in rhs[:-1]])

    def pieces(self, e):
        """``(text, latex)`` pieces of a sum, to break into lines."""
        pt, pl = (lambda x: text(x, self.notation)), (lambda x: latex(x, self.notation))
        if isinstance(e, Terms):
            order = self.notation.order_terms
            return list(zip(e.pieces(pt, " ", order=order), e.pieces(pl, r"\,", (r"\bigl(", r"\bigr)"), order)))
        return layout.tokens(e, pt, pl, (r"\bigl(", r"\bigr)"), order=self.notation.order_terms,
                             terms=self.notation.sum_terms)

    def broken_rows(self, head, e, head_text, tail=("", "")):
        if not isinstance(e, (sp.Basic, Terms)) or isinstance(e, sp.MatrixBase):
            return [head + self.math(e) + tail[1]]
        pieces = self.pieces(e)
        if tail[0]:
            pieces.append(tail)
        lines = layout.pack(pieces, layout.width_pt, layout.BREAK_PT, which=1)
        return [head + lines[0]] + [r"&\quad {}" + ln for ln in lines[1:]]

    def _text(self, r):
        if isinstance(r, Math):
            return r.text
        if isinstance(r, Terms):
            return r.render(lambda x: text(x, self.notation), " ", order=self.notation.order_terms)
        return text(r, self.notation) if isinstance(r, sp.Basic) else str(r)

    def long(self, b) -> bool:
        rhs = b.rhs if isinstance(b.rhs, list) else [b.rhs]
        last = rhs[-1]
        if isinstance(last, sp.MatrixBase) or not isinstance(last, (sp.Basic, Terms)):
            return False
        return self.wider_than_line(b.lhs.text, rhs)

    def wider_than_line(self, lhs_text, rhs) -> bool:
        """Whether ``lhs = rhs_1 = ... = rhs_k`` on one line is wider than the page (a long sum is,
        without printing it: :func:`~symkin.report.layout.surely_wider`)."""
        if any(layout.surely_wider(r, points=layout.LINE_PT) for r in rhs):
            return True
        whole = " = ".join([lhs_text] + [self._text(r) for r in rhs])
        return layout.width_pt(whole) > layout.LINE_PT

    def b_equation(self, b):
        if self.long(b):
            out = self.aligned(self.align_rows(b))
        else:
            rhs = b.rhs if isinstance(b.rhs, list) else [b.rhs]
            out = self.display(b.lhs.latex + "".join(" = " + self.math(r) for r in rhs))
        return out + ("\n" + self.escape(b.note) if b.note else "")

    def b_elements(self, b):
        rows = []
        for e in b.items:
            rows.extend(self.align_rows(e))
        return self.aligned(rows)

    def b_constanttable(self, b):
        lines = ["\\begin{longtable}{@{}l p{0.66\\linewidth} r@{}}",
                 "\\hline", "constant & definition & value \\\\", "\\hline", "\\endhead", "\\hline", "\\endfoot"]
        for sym, definition, value in b.rows:
            v = "" if value is None else "$" + latex(value, self.notation) + "$"
            lines.append("$%s$ & $%s$ & %s \\\\" % (latex(sym, self.notation), self.inline_breakable(definition), v))
        lines.append("\\end{longtable}")
        return "\n".join(lines)

    def inline_breakable(self, e):
        """Inline math of a sum that TeX may break after each ``+``/``-`` (``\\allowbreak``)."""
        return r"\allowbreak ".join(p[1] for p in self.pieces(e))

    def b_table(self, b):
        cols = len(b.header)
        head = " & ".join(self.text_part(h) for h in b.header)
        rows = [" & ".join(self.text_part(c) for c in row) + " \\\\" for row in b.rows]
        return ("\\begin{center}\n\\begin{tabular}{" + "c" * cols + "}\n\\hline\n" + head + " \\\\\n\\hline\n"
                + "\n".join(rows) + "\n\\hline\n\\end{tabular}\n\\end{center}")

    def legend(self):
        items = legend_bullets(self.notation, "latex")
        joints = joint_legend(self.notation, "latex")
        if not items and not joints:
            return ""
        out = [self.b_heading(Heading("Notation", 2))]
        lines = ["$%s$ = %s (joint %d)" % (jn.latex(), self.escape(name), jn.index) for jn, name in joints]
        if items:
            lines.append(", ".join("$" + it + "$" for it in items))
        return "\n".join(out) + "\n" + "\n\n".join(lines)

    def wrap(self, doc, blocks):
        body = "\n\n".join(blocks)
        if not self.standalone:
            return body + "\n"
        return (PREAMBLE % {"title": self.escape(doc.title)}) + body + "\n\n\\end{document}\n"


PREAMBLE = r"""%% Generated by symkin derive; compile with pdflatex.
\documentclass[10pt]{article}
\usepackage[a4paper,margin=2.2cm]{geometry}
\usepackage{amsmath,amssymb}
\usepackage{longtable}
\setcounter{MaxMatrixCols}{30}
\allowdisplaybreaks
\setlength{\emergencystretch}{3em}
\setlength{\parindent}{0pt}
\setlength{\parskip}{0.6em}
\begin{document}
\begin{center}\Large %(title)s\end{center}

"""
