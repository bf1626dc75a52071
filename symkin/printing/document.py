"""The document model of a derivation (headings, equations, tables) and its text, LaTeX and Markdown renderers."""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..escaping import latex_char, markdown_code, markdown_text, visible
from ..symbolic import as_expr
from . import layout
from .notation import DDOT, DOT, GREEK, Notation
from .printers import display_width, latex, matrix_text, text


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


def _legend_bullets(notation: Notation, fmt: str):
    items = []
    for (func, idx), expr in notation.legend_items():
        name = notation.shorthand_name(func, idx)
        if fmt == "text":
            items.append(f"{name} = {'cos' if func == 'c' else 'sin'}({_plain_sum(idx, notation, 'text')})")
        else:
            lname = "%s_{%s}" % (func, notation.separator.join(str(i) for i in idx))
            items.append("%s = \\%s(%s)" % (lname, "cos" if func == "c" else "sin", _plain_sum(idx, notation, "latex")))
    return items


def _plain_sum(idx, notation, fmt):
    parts = [notation.joints[i - 1].text() if fmt == "text" else notation.joints[i - 1].latex() for i in idx]
    return " + ".join(parts)


def _joint_legend(notation: Notation, fmt: str):
    """``q_1 = panda_joint1`` lines when the printed names differ from the spec's."""
    out = []
    for jn in notation.joints:
        shown = jn.text()
        if shown.replace("_", "") != jn.spec_name and GREEK.get(jn.base, jn.base) + jn.sub != jn.spec_name:
            out.append((jn, jn.spec_name))
    return out


class _Renderer:
    fmt = ""

    def __init__(self, notation: Notation):
        self.notation = notation

    def render(self, doc: Document) -> str:
        self.notation.reset()
        body = [self.block(b) for b in doc.blocks if not isinstance(b, Legend)]
        # the legend is printed where the document puts it, after every other block printed
        out = []
        it = iter(body)
        for b in doc.blocks:
            out.append(self.legend() if isinstance(b, Legend) else next(it))
        return self.wrap(doc, [x for x in out if x])

    def block(self, b):
        return getattr(self, "b_" + type(b).__name__.lower())(b)

    def legend(self):
        raise NotImplementedError

    def wrap(self, doc, blocks):
        raise NotImplementedError


class TextRenderer(_Renderer):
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
        one = head + self.expr(e) + tail
        if layout.text_columns(one) <= layout.TEXT_COLUMNS or not isinstance(e, (sp.Basic, Terms)):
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
        return layout.tokens(e, pt, order=self.notation.order_terms)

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
        items = _legend_bullets(self.notation, "text")
        joints = _joint_legend(self.notation, "text")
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
        else:
            out.append(latex_char(ch))          # specials, line breaks, other non-ASCII: symkin.escaping
        i += 1
    return "".join(out)


def _md_escape(s: str) -> str:
    """Markdown-escape plain text (:func:`symkin.escaping.markdown_text`: no raw HTML, links or line
    breaks), keeping balanced `code` spans as they are (HTML inside a code span is text)."""
    s = visible(s)
    pieces = s.split("`")
    if len(pieces) % 2 == 0:          # unbalanced: escape everything
        return markdown_text(s)
    return "`".join(p if k % 2 else markdown_text(p) for k, p in enumerate(pieces))


class LatexRenderer(_Renderer):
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
        whole = " = ".join([b.lhs.text] + [self._text(r) for r in rhs])
        if len(rhs) > 1 and layout.width_pt(whole) > layout.LINE_PT:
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
        return layout.tokens(e, pt, pl, (r"\bigl(", r"\bigr)"), order=self.notation.order_terms)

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
        whole = " = ".join([b.lhs.text] + [self._text(r) for r in rhs])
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
        items = _legend_bullets(self.notation, "latex")
        joints = _joint_legend(self.notation, "latex")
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
        items = _legend_bullets(self.notation, "latex")
        joints = _joint_legend(self.notation, "latex")
        if not items and not joints:
            return ""
        lines = [self.b_heading(Heading("Notation", 2)), ""]
        lines += ["- $%s$ = %s (joint %d)" % (jn.latex(), markdown_code(name), jn.index) for jn, name in joints]
        if items:
            lines.append("- " + ", ".join("$" + it + "$" for it in items))
        return "\n".join(lines)

    def wrap(self, doc, blocks):
        return "# " + self.escape(doc.title) + "\n\n" + "\n\n".join(blocks) + "\n"


RENDERERS = {"text": TextRenderer, "latex": LatexRenderer, "markdown": MarkdownRenderer}


def render(doc: Document, notation: Notation, fmt: str = "text", **options) -> str:
    """Render a :class:`Document` as ``text``, ``latex`` (a complete document) or ``markdown``."""
    if fmt not in RENDERERS:
        raise ValueError(f"unknown format {fmt!r}; pick one of {', '.join(RENDERERS)}")
    return RENDERERS[fmt](notation, **options).render(doc)
