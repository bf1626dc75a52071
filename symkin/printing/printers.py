"""The text (Unicode) and LaTeX printers of SymPy expressions in textbook notation (``a_1 c_1 + a_2 c_12``)."""
from __future__ import annotations

import unicodedata

import sympy as sp
from sympy.printing.conventions import split_super_sub
from sympy.printing.latex import LatexPrinter as _SympyLatexPrinter
from sympy.printing.str import StrPrinter as _SympyStrPrinter

from .notation import GREEK, Notation, _text_name
from .numbers import float_latex, float_text


_KEYS: dict = {}


def _factor_key(f, notation):
    """Textbook order of the factors of a product: number, parameters, c_i/s_i by joint index,
    joint variables and rates, then the rest (sums, other functions). Memoised per notation."""
    cache = _KEYS.setdefault(id(notation), {}) if notation is not None else None
    if cache is not None:
        k = cache.get(f)
        if k is None:
            if len(cache) > 100000:
                cache.clear()
            k = cache[f] = _factor_key_of(f, notation)
        return k
    return _factor_key_of(f, notation)


def _factor_key_of(f, notation):
    base = f.base if isinstance(f, sp.Pow) else f
    if f.is_Number:
        return (0, ())
    if isinstance(base, (sp.sin, sp.cos)):
        idx = notation.trig_indices(base.args[0]) if notation is not None else None
        return (2, (len(idx), idx) if idx else (99, ()), 0 if isinstance(base, sp.cos) else 1,
                sp.default_sort_key(f))
    if base.is_Symbol:
        if notation is not None and base in notation.symbol_map:
            jn, dots = notation.symbol_map[base]
            if dots == 0:           # a (prismatic) joint variable reads like a length: d_3 c_1 s_2
                return (1, 1, jn.index, sp.default_sort_key(f))
            return (3, dots, jn.index, sp.default_sort_key(f))
        return (1, 0, sp.default_sort_key(f))
    return (4, sp.default_sort_key(f))


def _ordered_mul(expr, notation):
    args = list(sp.Mul.make_args(expr))
    if not any(isinstance(a.base if isinstance(a, sp.Pow) else a, (sp.sin, sp.cos)) or
               (notation is not None and (a.base if isinstance(a, sp.Pow) else a) in notation.symbol_map)
               for a in args):
        return None
    ordered = sorted(args, key=lambda f: _factor_key(f, notation))
    return sp.Mul(*ordered, evaluate=False)


class _OrderedProducts:
    """Mixin: print products in textbook order (see :func:`_factor_key`), sums in SymPy's order."""

    def _print_Mul(self, expr):
        ordered = _ordered_mul(expr, self.notation)
        if ordered is None:
            return super()._print_Mul(expr)
        old = self._settings.get("order")
        self._settings["order"] = "none"
        try:
            return super()._print_Mul(ordered)
        finally:
            self._settings["order"] = old

    def _print_Add(self, expr, order=None):
        return super()._print_Add(expr, order=order or self._base_order)

    def _as_ordered_terms(self, expr, order=None):
        resolved = order or self.order
        if self.notation is not None and expr.is_Add and isinstance(resolved, str) and resolved not in ("old", "none"):
            return self.notation.sum_terms(expr, resolved)      # what the branch below computes, memoised
        terms = super()._as_ordered_terms(expr, order=order)
        if self.notation is not None and expr.is_Add:
            terms = self.notation.order_terms(terms)
        return terms


class TextPrinter(_OrderedProducts, _SympyStrPrinter):
    """Unicode text: ``a_1 c_1 + a_2 c_12``, ``θ̇_1``, ``α_2``; products with a space."""

    printmethod = "_symkin_text"

    def __init__(self, notation: Notation | None = None, settings=None):
        s = {"full_prec": False}
        s.update(settings or {})
        super().__init__(s)
        self.notation = notation
        self._base_order = self._settings.get("order") or "lex"

    def doprint(self, expr):
        return super().doprint(expr).replace("*", " ")

    def _print_Symbol(self, expr):
        if self.notation and expr in self.notation.symbol_map:
            jn, dots = self.notation.symbol_map[expr]
            return jn.text(dots)
        if self.notation and expr in self.notation.torque_map:
            return "τ_" + self.notation.torque_map[expr].sub
        if self.notation and expr in self.notation.renamed:
            return self.notation.renamed[expr][0]
        return _text_name(expr.name)

    def _print_Pow(self, expr, rational=False):
        if expr.exp == sp.S.Half:
            return "√(%s)" % self._print(expr.base)
        if expr.exp.is_Integer and expr.exp > 1:
            sup = str(expr.exp).translate(str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹"))
            return self.parenthesize(expr.base, sp.printing.precedence.PRECEDENCE["Pow"]) + sup
        return super()._print_Pow(expr, rational).replace("**", "^")

    def _trig(self, expr, func):
        n = self.notation
        if n is not None and n.shorthand:
            idx = n.trig_indices(expr.args[0])
            if idx is not None:
                n.note_used(func, idx, expr)
                return n.shorthand_name(func, idx)
        return "%s(%s)" % ("cos" if func == "c" else "sin", self._print(expr.args[0]))

    def _print_cos(self, expr):
        return self._trig(expr, "c")

    def _print_sin(self, expr):
        return self._trig(expr, "s")

    def _print_Pi(self, expr):
        return "π"

    def _print_sign(self, expr):
        return "sgn(%s)" % self._print(expr.args[0])

    def _print_Equality(self, expr):
        return "%s = %s" % (self._print(expr.lhs), self._print(expr.rhs))

    def _print_ImmutableDenseMatrix(self, expr):
        return "[" + "; ".join(", ".join(self._print(x) for x in expr.row(i)) for i in range(expr.rows)) + "]"

    _print_MutableDenseMatrix = _print_ImmutableDenseMatrix

    def _print_Float(self, expr):
        return float_text(expr)


class LatexPrinter(_OrderedProducts, _SympyLatexPrinter):
    """LaTeX with the shorthand: ``a_{1} c_{1} + a_{2} c_{12}``, ``\\dot{\\theta}_{1}``."""

    printmethod = "_symkin_latex"

    def __init__(self, notation: Notation | None = None, settings=None):
        s = {"full_prec": False, "mul_symbol": None}
        s.update(settings or {})
        super().__init__(s)
        self.notation = notation
        self._base_order = self._settings.get("order") or "lex"

    def _print_Symbol(self, expr, style="plain"):
        if self.notation and expr in self.notation.symbol_map:
            jn, dots = self.notation.symbol_map[expr]
            return jn.latex(dots)
        if self.notation and expr in self.notation.torque_map:
            return r"\tau_{%s}" % self.notation.torque_map[expr].sub
        if self.notation and expr in self.notation.renamed:
            return self.notation.renamed[expr][1]
        base, sup, sub = split_super_sub(expr.name)
        if len(base) > 1 and base.isalpha() and base not in GREEK and not sup:
            # one symbol, not a product: lc2 -> \mathit{lc}_{2} (not l c_2)
            subs = ("_{%s}" % " ".join(sub)) if sub else ""
            return r"\mathit{%s}%s" % (base, subs)
        return super()._print_Symbol(expr, style)

    def _trig(self, expr, func, exp):
        n = self.notation
        if n is not None and n.shorthand:
            idx = n.trig_indices(expr.args[0])
            if idx is not None:
                n.note_used(func, idx, expr)
                name = "%s_{%s}" % (func, n.separator.join(str(i) for i in idx))
                return name if exp is None else "%s^{%s}" % (name, exp)
        fn = r"\cos" if func == "c" else r"\sin"
        arg = self._print(expr.args[0])
        head = fn if exp is None else "%s^{%s}" % (fn, exp)
        return r"%s\left(%s\right)" % (head, arg)

    def _print_Pi(self, expr):
        return r"\pi"

    def _print_sign(self, expr, exp=None):
        body = r"\operatorname{sgn}\left(%s\right)" % self._print(expr.args[0])
        return body if exp is None else r"%s^{%s}" % (body, exp)

    def _print_cos(self, expr, exp=None):
        return self._trig(expr, "c", exp)

    def _print_sin(self, expr, exp=None):
        return self._trig(expr, "s", exp)

    def _print_Float(self, expr):
        return float_latex(expr)

    def _print_Mul(self, expr):
        c, rest = expr.as_coeff_Mul()
        if c.is_Rational and not c.is_Integer and rest != 1 and not rest.is_Number:
            # a textbook's leading fraction, \tfrac{1}{2} K_7 c_3, not a tall \frac{K_7 c_3}{2}
            neg = c < 0
            body = self._print(rest)
            if rest.is_Add:
                body = r"\left(%s\right)" % body
            return r"%s\tfrac{%d}{%d} %s" % ("- " if neg else "", abs(c.p), c.q, body)
        return super()._print_Mul(expr)

    def _print_atan2(self, expr, exp=None):
        y, x = expr.args
        return r"\operatorname{atan2}\left(%s, %s\right)" % (self._print(y), self._print(x))


def text(expr, notation: Notation | None = None) -> str:
    return _printed(TextPrinter, expr, notation)


def latex(expr, notation: Notation | None = None) -> str:
    return _printed(LatexPrinter, expr, notation)


def _printed(printer, expr, notation):
    """``printer(notation).doprint(expr)``, printed once per notation (its :meth:`~Notation.memo`):
    the shorthand an expression used (``c_12`` for ``cos(q1 + q2)``, the document's legend) is noted
    again each time its memoised print is used, as printing it would."""
    if notation is None or not isinstance(expr, sp.Basic):
        return printer(notation).doprint(expr)
    def compute():
        outer, notation.used = notation.used, {}
        try:
            out = printer(notation).doprint(expr)
        finally:
            used, notation.used = notation.used, outer
        return out, used
    out, used = notation.memo().get((printer, expr), compute)
    notation.used.update(used)
    return out


def matrix_text(M, notation: Notation | None = None, lhs: str = "") -> str:
    """A matrix as aligned columns between Unicode brackets, ``lhs = `` on the middle row."""
    rows, cols = M.shape
    cells = [[text(M[i, j], notation) for j in range(cols)] for i in range(rows)]
    return grid_text(cells, lhs)


def grid_text(cells, lhs: str = "") -> str:
    rows = len(cells)
    cols = len(cells[0]) if rows else 0
    widths = [max(display_width(cells[i][j]) for i in range(rows)) for j in range(cols)]
    lines = []
    prefix = f"{lhs} = " if lhs else ""
    pad = " " * display_width(prefix)
    mid = (rows - 1) // 2
    for i in range(rows):
        if rows == 1:
            lb, rb = "[", "]"
        elif i == 0:
            lb, rb = "⎡", "⎤"
        elif i == rows - 1:
            lb, rb = "⎣", "⎦"
        else:
            lb, rb = "⎢", "⎥"
        body = "  ".join(cells[i][j] + " " * (widths[j] - display_width(cells[i][j])) for j in range(cols))
        lines.append((prefix if i == mid else pad) + f"{lb} {body} {rb}")
    return "\n".join(lines)


def display_width(s: str) -> int:
    """Display width in a terminal: combining marks (the dots of q̇, q̈) take no column."""
    return sum(1 for ch in s if not unicodedata.combining(ch))

