"""Page layout: how wide printed math is, whether a matrix fits the line, and long sums broken into lines.

Widths are estimated from the text rendering (one place, so that every format makes the same
decisions): :func:`width_pt` is the width in points of the LaTeX rendering at 10 pt (math italic
letters about 5.2 pt, subscripts 3.6 pt, a binary ``+`` with its spaces 12 pt). The derivation prints
a matrix whole only when it fits :data:`LINE_PT` (the text width of the portrait page), else element
by element; a long element is broken before a ``+`` or ``-`` into lines of :data:`BREAK_PT` (LaTeX,
Markdown) or :data:`TEXT_COLUMNS` characters (text). Nothing is ever scaled.
"""
from __future__ import annotations

import re
import unicodedata

import sympy as sp

from ..sympy_helpers import as_expr

LINE_PT = 470.0          # \textwidth of the portrait page (A4, 2.2 cm margins), in pt
BREAK_PT = 385.0         # a line of a broken equation, after its "M_{11} =" and the continuation indent
TEXT_COLUMNS = 100       # a line of the text format

_BINARY = 12.2
_WIDTHS = {".": 2.8, ",": 4.5, "(": 3.9, ")": 3.9, "[": 2.8, "]": 2.8, "=": 13.3, "√": 8.3, "/": 5.0,
           "π": 5.7, "·": 2.8, "⋯": 13.3, "×": 12.2, "∞": 10.0}
_SUPERSCRIPTS = set("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺")
_ENDS_SUBSCRIPT = set(" +-*/()=,[]^;") | _SUPERSCRIPTS


_SUPER = str.maketrans("0123456789-+", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺")
_E_NOTATION = re.compile(r"(?<=\d)e([-+]?\d+)")


def width_pt(text: str) -> float:
    """Estimated width (pt) of the LaTeX rendering of ``text``, the text printer's form of some math."""
    # 3.3e-5 prints as 3.3 × 10^{-5}
    text = _E_NOTATION.sub(lambda m: " × 10" + m.group(1).translate(_SUPER), text)
    w = 0.0
    sub = False
    i = 0
    n = len(text)
    while i < n:
        ch = text[i]
        if unicodedata.combining(ch):
            i += 1
            continue
        if ch == "_":
            sub = True
            i += 1
            continue
        if ch in _ENDS_SUBSCRIPT:
            sub = False
        if ch == " ":
            # " + " / " - ": a binary operator with its spaces; other spaces vanish in math mode
            if i + 2 < n and text[i + 1] in "+-×" and text[i + 2] == " ":
                w += _BINARY
                i += 3
                continue
            if i > 0 and text[i - 1] == ",":
                w += 3.3                    # [a,\ b]
            i += 1
            continue
        if ch in _SUPERSCRIPTS:
            w += 3.6
        elif ch in "+-":
            w += 7.8
        elif ch in _WIDTHS:
            w += _WIDTHS[ch]
        else:
            w += 3.7 if sub else 5.2
        i += 1
    return w


def text_columns(text: str) -> int:
    return sum(1 for ch in text if not unicodedata.combining(ch))


def matrix_width_pt(cells, lhs_text: str = "") -> float:
    """Width of a bmatrix of text ``cells`` (rows of strings) after ``lhs =``."""
    cols = len(cells[0]) if cells else 0
    widths = [max(width_pt(r[j]) for r in cells) for j in range(cols)]
    return (width_pt(lhs_text) + (13.3 if lhs_text else 0.0) + sum(widths) + 10.0 * max(cols - 1, 0) + 12.0)


def ordered_terms(expr, order=None):
    """The terms of a sum in the order the printers print them (``order``: the notation's
    :meth:`~symkin.printing.Notation.order_terms`, named constants by number)."""
    expr = as_expr(expr)
    if not expr.is_Add:
        return [expr]
    terms = expr.as_ordered_terms(order="lex")
    return order(terms) if order else terms


def surely_wider(expr, columns: float = float("inf"), points: float = float("inf")) -> bool:
    """Whether the one-line text of ``expr`` is certainly more than ``columns`` columns or (its
    :func:`width_pt`) more than ``points`` wide, known without printing it: a sum of ``k`` terms
    prints ``k - 1`` binary operators `` + `` / `` - `` (3 columns, 12.2 pt each) between ``k``
    non-empty terms (at least a column each). False when that bound does not decide it."""
    if not isinstance(expr, sp.Basic) or not expr.is_Add:
        return False
    k = len(expr.args)
    return 4 * k - 3 > columns or _BINARY * (k - 1) > points


def tokens(expr, print_text, print_other=None, open_close=("(", ")"), order=None, terms=None):
    """``[(text, other)]`` pieces of ``expr`` to pack into lines: ``("K_1", "K_{1}")``,
    ``(" + K_2 c_2²", " + K_{2} c_{2}^{2}")``, ...; a term that is a product with a sum in it is opened
    up (``a_2 (``, its terms, ``)``) so that it can break too. ``print_other`` is the second format's
    printer (LaTeX), ``open_close`` its parentheses (``\\bigl(``, ``\\bigr)``: ``\\left( \\right)``
    cannot span lines). ``terms(expr)``: the terms of a sum in print order, when the caller has them
    memoised (the notation's :meth:`~symkin.printing.Notation.sum_terms`: what :func:`ordered_terms`
    gives with its ``order_terms``)."""
    other = print_other or print_text
    out = []
    for k, term in enumerate(terms(expr) if terms is not None and as_expr(expr).is_Add
                             else ordered_terms(expr, order)):
        coeff, rest = term.as_coeff_Mul()
        neg = coeff.is_negative or (coeff == 1 and term.could_extract_minus_sign() and not term.is_Add)
        body = -term if neg else term
        sign = ("-" if neg else "") if k == 0 else (" - " if neg else " + ")
        inner = [f for f in sp.Mul.make_args(body) if f.is_Add]
        if len(inner) == 1 and len(sp.Add.make_args(inner[0])) > 2:
            outside = sp.Mul(*[f for f in sp.Mul.make_args(body) if f is not inner[0]])
            head_t = "" if outside == 1 else print_text(outside) + " "
            head_o = "" if outside == 1 else other(outside) + " "
            out.append((sign + head_t + "(", sign + head_o + open_close[0]))
            sub = tokens(inner[0], print_text, print_other, open_close, order, terms)
            out.extend(sub)
            out.append((")", open_close[1]))
        else:
            out.append((sign + print_text(body), sign + other(body)))
    return out


def pack(pieces, measure, limit, which: int = 1):
    """Greedy lines of ``pieces`` (the pairs of :func:`tokens`): pieces are added to a line while
    ``measure`` of their text forms stays within ``limit``; each line is returned in form ``which``
    (0 text, 1 the other). A piece that starts a line keeps its operator (``+ K_7 c_5``)."""
    lines, line, width = [], [], 0.0
    for t, o in pieces:
        w = measure(t)
        if line and width + w > limit:
            carry = []
            while len(line) > 1 and line[-1][0].endswith("("):      # never end a line with "a_2 ("
                carry.insert(0, line.pop())
            lines.append(line)
            line = [(x.lstrip(), y.lstrip()) if k == 0 else (x, y) for k, (x, y) in enumerate(carry + [(t, o)])]
            width = sum(measure(x) for x, _ in line)
        else:
            line.append((t, o))
            width += w
    if line or not lines:
        lines.append(line)
    return ["".join(p[which] for p in ln) for ln in lines]
