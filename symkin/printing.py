"""Textbook notation for SymPy expressions: ``cos(q1) -> c_1``, ``sin(q1 + q2) -> s_12``.

Printing is a *view*: nothing here changes what a quantity is. The pieces:

* :class:`Notation` -- how one robot's symbols print: joint variables (``theta_1``, ``d_3`` or the
  spec's names, index-based ``q_i`` for long URDF names), their rates (``\\dot q_1``), the
  parameters (``a_1``, ``alpha_1``, ``m_1``), and the trigonometric shorthand it used (for the legend).
* :func:`collapse_trig` -- a fast, rule-based trigonometric simplifier for kinematic expressions:
  it expands to a sum of products and merges ``c_a c_b - s_a s_b -> c_{a+b}``,
  ``s_a c_b + c_a s_b -> s_{a+b}`` (and the differences) and ``s_a^2 + c_a^2 -> 1`` until nothing
  changes, then collects the terms by parameter. It never runs SymPy's general ``simplify``.
* :class:`Budget` -- a wall-clock budget (``SIGALRM``) so that a simplification that runs too long
  is abandoned and the unsimplified form is printed instead; :func:`simplify` uses it.
* :class:`TextPrinter` (Unicode, ``a_1 c_1 + a_2 c_12``) and :class:`LatexPrinter`
  (``a_{1} c_{1} + a_{2} c_{12}``), subclasses of SymPy's ``StrPrinter`` / ``LatexPrinter``.
* :func:`matrix_text` -- a matrix as aligned rows between Unicode brackets, for a terminal.
"""
from __future__ import annotations

import re
import signal
import threading
import time
import unicodedata
from collections import Counter
from dataclasses import dataclass, field

import sympy as sp
from sympy.printing.conventions import split_super_sub
from sympy.printing.latex import LatexPrinter as _SympyLatexPrinter
from sympy.printing.str import StrPrinter as _SympyStrPrinter

from .expr import as_expr

# --------------------------------------------------------------------------- names

GREEK = {
    "alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "epsilon": "ε", "zeta": "ζ", "eta": "η",
    "theta": "θ", "iota": "ι", "kappa": "κ", "lambda": "λ", "mu": "μ", "nu": "ν", "xi": "ξ",
    "pi": "π", "rho": "ρ", "sigma": "σ", "tau": "τ", "phi": "φ", "chi": "χ", "psi": "ψ", "omega": "ω",
    "Gamma": "Γ", "Delta": "Δ", "Theta": "Θ", "Lambda": "Λ", "Xi": "Ξ", "Sigma": "Σ", "Phi": "Φ",
    "Psi": "Ψ", "Omega": "Ω",
}
_SHORT_NAME = re.compile(r"^([A-Za-z]{1,6}?)_?(\d+)$")
DOT, DDOT = "\u0307", "\u0308"     # combining dot above, diaeresis


def _text_name(name: str) -> str:
    """``alpha1 -> α_1``, ``lc2 -> lc_2``, ``I_zz1 -> I_zz1`` (SymPy's sub/superscript convention)."""
    base, sup, sub = split_super_sub(name)
    base = GREEK.get(base, base)
    out = base
    if sub:
        out += "_" + "".join(GREEK.get(s, s) for s in sub)
    if sup:
        out += "^" + "".join(GREEK.get(s, s) for s in sup)
    return out


def _latex_name(name: str) -> str:
    return _SympyLatexPrinter()._print(sp.Symbol(name))


@dataclass
class JointName:
    """How joint ``index`` (1-based) prints: ``base`` and ``sub`` (``theta`` and ``1``)."""
    index: int
    base: str
    sub: str
    spec_name: str

    def text(self, dots: int = 0) -> str:
        b = GREEK.get(self.base, self.base)
        return b[0] + (DOT if dots == 1 else DDOT if dots == 2 else "") + b[1:] + f"_{self.sub}"

    def latex(self, dots: int = 0) -> str:
        b = ("\\" + self.base) if self.base in GREEK else self.base
        if dots == 1:
            b = r"\dot{%s}" % b
        elif dots == 2:
            b = r"\ddot{%s}" % b
        return f"{b}_{{{self.sub}}}"


def one_line(text: str) -> str:
    """A name from a file (URDF joint names may hold anything) as one line of printable text."""
    return " ".join("".join(ch if ch.isprintable() else " " for ch in str(text)).split())


class Notation:
    """How one robot's symbols print, and which shorthand a document used.

    ``shorthand=False`` prints ``cos(q_1 + q_2)`` instead of ``c_12``.
    """

    def __init__(self, robot, shorthand: bool = True, joint_symbols: str = "spec"):
        self.robot = robot
        self.shorthand = shorthand
        self.n = robot.n
        if joint_symbols not in ("spec", "textbook", "q"):
            raise ValueError(f"joint_symbols {joint_symbols!r}: pick one of spec, textbook, q")
        self.joints: list[JointName] = self._joint_names(robot, joint_symbols)
        self.q = list(robot.q)
        self.qd = list(robot.qd)
        self.qdd = list(robot.qdd)
        # symbol -> (JointName, number of dots)
        self.symbol_map = {}
        for k, jn in enumerate(self.joints):
            self.symbol_map[self.q[k]] = (jn, 0)
            self.symbol_map[self.qd[k]] = (jn, 1)
            self.symbol_map[self.qdd[k]] = (jn, 2)
        self.index = {self.q[k]: k + 1 for k in range(self.n)}
        self.separator = "," if self.n >= 10 else ""
        self.used: dict[tuple, sp.Expr] = {}     # ("c", (1, 2)) -> cos(q1 + q2)

    @staticmethod
    def _joint_names(robot, style="spec") -> list[JointName]:
        """``spec``: the spec's names (``q1 -> q_1``, ``theta2 -> θ_2``), index-based ``q_i`` for long
        (URDF) names; ``textbook``: ``θ_i`` for revolute and ``d_i`` for prismatic joints (the spec's
        names when that would clash with a parameter); ``q``: ``q_i`` for every joint."""
        if style == "q":
            return [JointName(k + 1, "q", str(k + 1), one_line(j.name)) for k, j in enumerate(robot.joints)]
        if style == "textbook":
            names = [JointName(k + 1, "d" if j.type.value == "prismatic" else "theta", str(k + 1), one_line(j.name))
                     for k, j in enumerate(robot.joints)]
            taken = {str(p) for p in robot.parameters}
            if not any(f"{jn.base}{jn.sub}" in taken or f"{jn.base}_{jn.sub}" in taken for jn in names):
                return names
        names = []
        for k, j in enumerate(robot.joints):
            m = _SHORT_NAME.match(j.name)
            if m and "joint" not in j.name.lower():
                names.append(JointName(k + 1, m.group(1), m.group(2), one_line(j.name)))
            else:
                names.append(None)
        shown = [(jn.base, jn.sub) for jn in names if jn is not None]
        if None in names or len(set(shown)) != len(shown):
            # long (URDF) names or clashes: index-based q_i for every joint
            names = [JointName(k + 1, "q", str(k + 1), one_line(j.name)) for k, j in enumerate(robot.joints)]
        return names

    # -- shorthand ---------------------------------------------------------------
    def trig_indices(self, arg):
        """``q1 + q2 -> (1, 2)`` when ``arg`` is a sum of distinct joint angles, else ``None``."""
        terms = sp.Add.make_args(arg)
        idx = []
        for t in terms:
            if t not in self.index:
                return None
            idx.append(self.index[t])
        if len(set(idx)) != len(idx):
            return None
        return tuple(sorted(idx))

    def shorthand_name(self, func: str, indices) -> str:
        return func + "_" + self.separator.join(str(i) for i in indices)

    def note_used(self, func: str, indices, expr):
        self.used[(func, tuple(indices))] = expr

    def legend_items(self):
        """``[(shorthand expr string key, full expression)]`` in a stable order: c before s, by length."""
        return sorted(self.used.items(), key=lambda kv: (len(kv[0][1]), kv[0][1], kv[0][0]))

    def reset(self):
        self.used.clear()


# --------------------------------------------------------------------------- printers


def _factor_key(f, notation):
    """Textbook order of the factors of a product: number, parameters, c_i/s_i by joint index,
    joint variables and rates, then the rest (sums, other functions)."""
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

    def _print_Equality(self, expr):
        return "%s = %s" % (self._print(expr.lhs), self._print(expr.rhs))

    def _print_ImmutableDenseMatrix(self, expr):
        return "[" + "; ".join(", ".join(self._print(x) for x in expr.row(i)) for i in range(expr.rows)) + "]"

    _print_MutableDenseMatrix = _print_ImmutableDenseMatrix

    def _print_Float(self, expr):
        return _float_str(expr)


def _float_str(x) -> str:
    v = float(x)
    if v == int(v) and abs(v) < 1e15:
        return f"{int(v)}.0"
    return f"{v:.6g}"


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

    def _print_cos(self, expr, exp=None):
        return self._trig(expr, "c", exp)

    def _print_sin(self, expr, exp=None):
        return self._trig(expr, "s", exp)

    def _print_Float(self, expr):
        return _float_str(expr)

    def _print_atan2(self, expr, exp=None):
        y, x = expr.args
        return r"\operatorname{atan2}\left(%s, %s\right)" % (self._print(y), self._print(x))


def text(expr, notation: Notation | None = None) -> str:
    return TextPrinter(notation).doprint(expr)


def latex(expr, notation: Notation | None = None) -> str:
    return LatexPrinter(notation).doprint(expr)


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


# --------------------------------------------------------------------------- budgets


class BudgetExceeded(BaseException):
    """Raised inside a :class:`Budget` whose time ran out (caught by that budget).

    A ``BaseException``, like ``KeyboardInterrupt``, so that library code's ``except Exception``
    does not swallow it.
    """

    def __init__(self, owner):
        super().__init__("time budget exceeded")
        self.owner = owner


class Budget:
    """``with Budget(2.0) as b: ...`` -- abandon the block after 2 s of wall time (``b.exceeded``).

    Uses ``SIGALRM``, so it interrupts pure-Python SymPy work; budgets nest (an inner one never
    outlives the outer one). Outside the main thread (no signals) the block runs unbounded and
    callers rely on their size limits instead.

    A signal handler's exception can be lost: Python runs the handler at the next bytecode, and
    after a garbage collection that is often a ``gc.callbacks`` function (Hypothesis installs one),
    whose exceptions are discarded as "unraisable". So once the time is up the alarm repeats every
    :attr:`REFIRE` seconds until the block is left; the budget's own bookkeeping is never
    interrupted.
    """

    REFIRE = 0.02
    _stack: list = []

    def __init__(self, seconds: float | None):
        self.seconds = seconds
        self.exceeded = False
        self.elapsed = 0.0
        self.deadline = None
        self._armed = False

    @staticmethod
    def _usable():
        return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()

    @staticmethod
    def _arm(seconds):
        signal.setitimer(signal.ITIMER_REAL, max(seconds, 1e-4), Budget.REFIRE)

    def __enter__(self):
        self._t0 = time.perf_counter()
        if self.seconds is None or not self._usable():
            return self
        self.deadline = self._t0 + max(self.seconds, 1e-3)
        outer = Budget._stack[-1] if Budget._stack else None
        if outer is not None and outer.deadline is not None and outer.deadline < self.deadline:
            self.deadline = outer.deadline
            self.owner = outer
        else:
            self.owner = self
        if not Budget._stack:
            self._previous_handler = signal.signal(signal.SIGALRM, Budget._fire)
        Budget._stack.append(self)
        self._armed = True
        Budget._arm(self.deadline - time.perf_counter())
        return self

    @staticmethod
    def _fire(signum, frame):
        if not Budget._stack or (frame is not None and frame.f_code in _BUDGET_CODE):
            return                      # between budgets, or in their bookkeeping: the alarm repeats
        raise BudgetExceeded(Budget._stack[-1].owner)

    def __exit__(self, exc_type, exc, tb):
        self.elapsed = time.perf_counter() - self._t0
        if not self._armed:             # unbounded (None, or not the main thread): leave any outer timer be
            return False
        signal.setitimer(signal.ITIMER_REAL, 0)     # an alarm before this line finds _fire's frame check
        Budget._stack.pop()
        if Budget._stack:
            outer = Budget._stack[-1]
            left = outer.deadline - time.perf_counter()
            if left <= 0:
                # the outer budget ran out while we were inside: let it fire now
                if exc_type is BudgetExceeded and exc.owner is self:
                    self.exceeded = True
                Budget._arm(Budget.REFIRE)          # in case this one is lost as well
                raise BudgetExceeded(outer.owner)
            Budget._arm(left)
        else:
            signal.signal(signal.SIGALRM, self._previous_handler)
        if exc_type is BudgetExceeded and exc.owner is self:
            self.exceeded = True
            return True
        return False


_BUDGET_CODE = frozenset({Budget.__enter__.__code__, Budget.__exit__.__code__, Budget._arm.__code__,
                          Budget._fire.__code__})


def run_within(seconds, fn, *args, **kwargs):
    """``(True, fn(...))`` or ``(False, None)`` when it did not finish within ``seconds``."""
    with Budget(seconds) as b:
        value = fn(*args, **kwargs)
    if b.exceeded:
        return False, None
    return True, value


# --------------------------------------------------------------------------- simplification


def _key(factors: Counter):
    return frozenset((b, e) for b, e in factors.items() if e != 0)


def _counter(key) -> Counter:
    return Counter(dict(key))


def _coeff_equal(a, b) -> bool:
    if a == b:
        return True
    if a.is_Float or b.is_Float:
        fa, fb = float(a), float(b)
        return abs(fa - fb) <= 1e-12 * max(abs(fa), abs(fb), 1e-300)
    return False


def _terms(expr):
    """``expr`` (expanded) as ``{factor key: numeric coefficient}``."""
    out = {}
    for t in sp.Add.make_args(expr):
        c, rest = t.as_coeff_Mul()
        k = _key(Counter(rest.as_powers_dict())) if rest != 1 else frozenset()
        out[k] = out.get(k, 0) + c
    return {k: v for k, v in out.items() if v != 0}


def _trig_factors(key):
    return [(b, e) for b, e in key if isinstance(b, (sp.cos, sp.sin)) and e.is_Integer and e > 0]


def _add_term(terms, k, c):
    v = terms.get(k, 0) + c
    if v == 0 or (getattr(v, "is_Float", False) and abs(float(v)) < 1e-300):
        terms.pop(k, None)
    else:
        terms[k] = v


def _try_merge(terms, k):
    """Try each rule on term ``k``; on success update ``terms`` and return True."""
    c = terms[k]
    fac = _counter(k)
    trig = _trig_factors(k)
    # Pythagoras: X s_a^2 + X c_a^2 -> X
    for b, e in trig:
        if e >= 2:
            other = sp.cos(b.args[0]) if isinstance(b, sp.sin) else sp.sin(b.args[0])
            f2 = fac.copy()
            f2[b] -= 2
            f2[other] += 2
            k2 = _key(f2)
            if k2 in terms and _coeff_equal(terms[k2], c):
                f3 = fac.copy()
                f3[b] -= 2
                del terms[k], terms[k2]
                _add_term(terms, _key(f3), c)
                return True
    # angle sums and differences over pairs of distinct trig factors
    for i, (b1, _) in enumerate(trig):
        for b2, _ in trig[i + 1:]:
            x, y = b1.args[0], b2.args[0]
            if x == y:
                continue
            base = fac.copy()
            base[b1] -= 1
            base[b2] -= 1
            for partner, target, sign in _rules(b1, b2, x, y):
                f2 = base.copy()
                for p in partner:
                    f2[p] += 1
                k2 = _key(f2)
                if k2 in terms and k2 != k and _coeff_equal(terms[k2], sign * c) and _clean(target):
                    del terms[k], terms[k2]
                    f3 = base.copy()
                    t_expr = target
                    t_c, t_rest = t_expr.as_coeff_Mul()
                    if t_rest != 1:
                        for tb, te in t_rest.as_powers_dict().items():
                            f3[tb] += te
                    _add_term(terms, _key(f3), c * t_c)
                    return True
    return False


def _clean(expr) -> bool:
    """True when the trig function in ``expr`` has a sum of *distinct* angles (``q1 + q2``), not ``2 q1 + q2``."""
    f = expr.as_coeff_Mul()[1]
    if not isinstance(f, (sp.sin, sp.cos)):
        return True
    seen = set()
    for t in sp.Add.make_args(f.args[0]):
        if t.is_Number:
            continue
        if not t.is_Symbol or t in seen:
            return False
        seen.add(t)
    return True


def _rules(b1, b2, x, y):
    """Partners of ``b1(x) b2(y)`` and what the pair becomes: ``(partner factors, result, sign)``.

    The term is ``C b1 b2``; when ``sign * C partner`` is also a term, the two are replaced by
    ``C * result``.
    """
    cx, sx, cy, sy = sp.cos(x), sp.sin(x), sp.cos(y), sp.sin(y)
    if isinstance(b1, sp.cos) and isinstance(b2, sp.cos):
        return [((sx, sy), sp.cos(x + y), -1), ((sx, sy), sp.cos(x - y), 1)]
    if isinstance(b1, sp.sin) and isinstance(b2, sp.sin):
        return [((cx, cy), -sp.cos(x + y), -1), ((cx, cy), sp.cos(x - y), 1)]
    if isinstance(b1, sp.sin):       # s_x c_y
        return [((cx, sy), sp.sin(x + y), 1), ((cx, sy), sp.sin(x - y), -1)]
    # c_x s_y
    return [((sx, cy), sp.sin(x + y), 1), ((sx, cy), sp.sin(y - x), -1)]


def collapse_trig(expr, collect=None, max_terms: int = 4000):
    """Merge products of sines and cosines into sines and cosines of sums (see the module doc).

    ``collect`` lists symbols to group the result by (``a1 (...) + d6 (...)``). Expressions whose
    expansion has more than ``max_terms`` terms are returned unchanged.
    """
    expr = as_expr(expr)
    if not expr.has(sp.sin, sp.cos):
        return sp.factor_terms(sp.expand(expr)) if expr.free_symbols else expr
    e = sp.expand(expr)
    if len(sp.Add.make_args(e)) > max_terms:
        return expr
    out = _collapse_terms(e)
    if out.has(sp.Pow):
        out = _reduce_pythagoras(out)
    return tidy(out, collect)


def tidy(expr, collect=None):
    """The shortest of ``expr``, its common factors pulled out, and ``expr`` collected by ``collect``."""
    cands = [expr, sp.factor_terms(expr)]
    syms = [s for s in (collect or []) if expr.has(s)]
    if syms:
        cands.append(sp.collect(expr, syms))
    return min(cands, key=sp.count_ops)


def _collapse_terms(e):
    """The merging loop of :func:`collapse_trig` on an expanded expression."""
    terms = _terms(e)
    changed = True
    while changed:
        changed = False
        for k in list(terms):
            if k in terms and _trig_factors(k) and _try_merge(terms, k):
                changed = True
    return sp.Add(*[c * sp.Mul(*[b ** ex for b, ex in k]) for k, c in terms.items()])


def size(expr) -> int:
    """Operation count of an expression (or the largest entry of a matrix)."""
    if isinstance(expr, sp.MatrixBase):
        return max((sp.count_ops(x) for x in expr), default=0)
    return sp.count_ops(expr)


@dataclass
class Simplified:
    value: object
    complete: bool = True         # False when some entry fell back to the raw form (budget/size)
    seconds: float = 0.0
    notes: list = field(default_factory=list)


def simplify(expr, budget: float | None = 2.0, collect=None, max_ops: int = 4000) -> Simplified:
    """:func:`collapse_trig` under a time budget; fall back to ``expr`` itself.

    Matrices are simplified entry by entry, each entry with the full ``budget``.
    """
    t0 = time.perf_counter()
    if isinstance(expr, sp.MatrixBase):
        out = sp.zeros(*expr.shape)
        complete = True
        for i in range(expr.rows):
            for j in range(expr.cols):
                r = simplify(expr[i, j], budget, collect, max_ops)
                out[i, j] = r.value
                complete &= r.complete
        return Simplified(out, complete, time.perf_counter() - t0)
    expr = as_expr(expr)
    if sp.count_ops(expr) > max_ops:
        return Simplified(expr, False, time.perf_counter() - t0, ["too large to simplify"])
    ok, value = run_within(budget, collapse_trig, expr, collect)
    if not ok:
        return Simplified(expr, False, time.perf_counter() - t0, ["simplification ran out of time"])
    return Simplified(value, True, time.perf_counter() - t0)


# --------------------------------------------------------------------------- documents
#
# A derivation is a list of blocks; the three renderers below turn it into text, a LaTeX
# document or Markdown. Math inside prose is a :class:`Math` (its text and LaTeX forms) or a
# SymPy object printed with the document's notation.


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

    def render(self, printer_fn, mul: str):
        out = ""
        for coef, var in self.items:
            coef = as_expr(coef)
            if coef == 0:
                continue
            neg = coef.could_extract_minus_sign() and not coef.is_Add
            c = -coef if neg else coef
            if var is None:
                body = printer_fn(c)
                if c.is_Add:
                    body = body
            elif c == 1:
                body = printer_fn(var)
            else:
                body = printer_fn(c)
                if c.is_Add:
                    body = ("(%s)" if mul == " " else r"\left(%s\right)") % body
                body += mul + printer_fn(var)
            if not out:
                out = ("-" if neg else "") + body
            else:
                out += (" - " if neg else " + ") + body
        return out or "0"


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
    (a chain ``lhs = r1 = r2``)."""
    lhs: Math
    rhs: object
    note: str = ""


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
    title: str
    blocks: list = field(default_factory=list)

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
            return e.render(lambda x: text(x, self.notation), " ")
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
            s = b.lhs.text + "".join(" = " + self.expr(r) for r in rhs)
        return s + (f"\n  ({b.note})" if b.note else "")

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
    rep = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
           "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
           "<": r"$<$", ">": r"$>$"}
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
        if ch in rep:
            out.append(rep[ch])
        elif ch in _UNICODE_TEX:
            out.append("$%s$" % _UNICODE_TEX[ch])
        elif ord(ch) > 127:
            out.append("?")
        else:
            out.append(ch)
        i += 1
    return "".join(out)


def _md_escape(s: str) -> str:
    """Markdown-escape plain text, keeping `code` spans as they are."""
    pieces = s.split("`")
    if len(pieces) % 2 == 0:          # unbalanced: escape everything
        pieces = [s]
    return "`".join(p if k % 2 else re.sub(r"([_*|\\$])", r"\\\1", p) for k, p in enumerate(pieces))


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
            return e.render(lambda x: latex(x, self.notation), r"\,")
        if isinstance(e, sp.MatrixBase):
            return self.matrix(e)
        return latex(e, self.notation)

    def matrix(self, M):
        rows = [" & ".join(latex(M[i, j], self.notation) for j in range(M.cols)) for i in range(M.rows)]
        return "\\begin{bmatrix}\n" + " \\\\\n".join(rows) + "\n\\end{bmatrix}"

    def text_part(self, p):
        if isinstance(p, str):
            return self.escape(p)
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
        return "\\[\n\\fitwidth{$\\displaystyle\n" + body + "\n$}\n\\]"

    def b_equation(self, b):
        rhs = b.rhs if isinstance(b.rhs, list) else [b.rhs]
        body = b.lhs.latex + "".join(" = " + self.math(r) for r in rhs)
        out = self.display(body)
        return out + ("\n" + self.escape(b.note) if b.note else "")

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
\usepackage[a4paper,landscape,margin=1.5cm]{geometry}
\usepackage{amsmath,amssymb}
\usepackage{graphicx}
%% shrink a display that is wider than the line (graphicx only: texlive-latex-base is enough)
\newcommand{\fitwidth}[1]{\resizebox{\ifdim\width>\linewidth\linewidth\else\width\fi}{!}{#1}}
\setcounter{MaxMatrixCols}{30}
\allowdisplaybreaks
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
        return "#" * (b.level + 1) + " " + b.text

    def b_bullets(self, b):
        return "\n".join("- " + self.parts(it) for it in b.items)

    def display(self, body):
        return "$$\n" + body + "\n$$"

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
        lines += ["- $%s$ = `%s` (joint %d)" % (jn.latex(), name, jn.index) for jn, name in joints]
        if items:
            lines.append("- " + ", ".join("$" + it + "$" for it in items))
        return "\n".join(lines)

    def wrap(self, doc, blocks):
        return "# " + doc.title + "\n\n" + "\n\n".join(blocks) + "\n"


RENDERERS = {"text": TextRenderer, "latex": LatexRenderer, "markdown": MarkdownRenderer}


def render(doc: Document, notation: Notation, fmt: str = "text", **options) -> str:
    """Render a :class:`Document` as ``text``, ``latex`` (a complete document) or ``markdown``."""
    if fmt not in RENDERERS:
        raise ValueError(f"unknown format {fmt!r}; pick one of {', '.join(RENDERERS)}")
    return RENDERERS[fmt](notation, **options).render(doc)


def _reduce_pythagoras(expr):
    """Use ``c_x^2 = 1 - s_x^2`` (or ``s_x^2 = 1 - c_x^2``) per angle where that makes ``expr`` shorter."""
    best, best_ops = expr, sp.count_ops(expr)
    angles = {f.args[0] for f in expr.atoms(sp.sin, sp.cos)}
    for x in sorted(angles, key=sp.default_sort_key):
        for a, b in ((sp.cos(x), sp.sin(x)), (sp.sin(x), sp.cos(x))):
            if not best.has(a ** 2) and not any(isinstance(p, sp.Pow) and p.base == a and p.exp >= 2
                                                for p in best.atoms(sp.Pow)):
                continue
            cand = _collapse_terms(sp.expand(_subs_square(best, a, b)))
            ops = sp.count_ops(cand)
            if ops < best_ops:
                best, best_ops = cand, ops
    return best


def _subs_square(expr, a, b):
    """Replace ``a**k`` (k >= 2) by ``a**(k % 2) (1 - b**2)**(k // 2)``."""
    reps = {}
    for p in expr.atoms(sp.Pow):
        if p.base == a and p.exp.is_Integer and p.exp >= 2:
            k = int(p.exp)
            reps[p] = a ** (k % 2) * (1 - b ** 2) ** (k // 2)
    return expr.xreplace(reps)


def det_collapsed(M, reduced: bool = True):
    """``det M`` of a matrix of polynomials in sines and cosines, small and exact.

    Laplace expansion over memoised minors in polynomial arithmetic (SymPy ``Poly``), each minor
    reduced modulo ``c_x^2 + s_x^2 = 1`` (every ``cos(x)^k`` with ``k >= 2`` rewritten), then the
    result collapsed into sines and cosines of sums. A 6x6 arm Jacobian takes about a second.
    """
    from itertools import combinations
    n = M.rows
    if n != M.cols:
        raise ValueError("det of a non-square matrix")
    entries = [[sp.expand(sp.expand_trig(M[i, j])) for j in range(n)] for i in range(n)]
    angles = sorted({f.args[0] for row in entries for e in row for f in e.atoms(sp.sin, sp.cos)},
                    key=sp.default_sort_key)
    trig = [f(x) for x in angles for f in (sp.cos, sp.sin)]
    others = sorted(set().union(*[e.free_symbols for row in entries for e in row]), key=sp.default_sort_key)
    gens = trig + others
    if not gens:
        return sp.Matrix(entries).det()
    P = [[sp.Poly(e, *gens) for e in row] for row in entries]
    pairs = [(2 * k, 2 * k + 1) for k in range(len(angles))]      # (cos index, sin index)

    floats = any(isinstance(x, sp.Float) for row in entries for e in row for x in e.atoms(sp.Float))

    def reduce(p):
        d = dict(p.as_dict())
        if floats:      # float round-off (URDF numbers) would otherwise grow into noise terms
            d = {m: c for m, c in d.items() if abs(float(c)) >= 1e-12}
        changed = True
        while changed:
            changed = False
            for mono in list(d):
                if mono not in d:
                    continue
                for ci, si in pairs:
                    if mono[ci] >= 2:
                        c = d.pop(mono)
                        m1 = list(mono)
                        m1[ci] -= 2
                        m2 = list(m1)
                        m2[si] += 2
                        for m, v in ((tuple(m1), c), (tuple(m2), -c)):
                            d[m] = d.get(m, 0) + v
                            if d[m] == 0 or (floats and abs(float(d[m])) < 1e-12):
                                del d[m]
                        changed = True
                        break
        return sp.Poly.from_dict(d, *gens, domain=p.domain) if d else sp.Poly(0, *gens)

    zero = sp.Poly(0, *gens)
    memo = {(): sp.Poly(1, *gens)}
    if not reduced:
        reduce = lambda p: p          # noqa: E731 - the plain determinant, for factoring
    for k in range(1, n + 1):
        col = k - 1
        for rows in combinations(range(n), k):
            total = zero
            for pos, r in enumerate(rows):
                e = P[r][col]
                if e.is_zero:
                    continue
                m = memo.get(rows[:pos] + rows[pos + 1:])
                if m is None or m.is_zero:
                    continue
                term = e * m                       # expansion along the last column
                total = total - term if (pos + col) % 2 else total + term
            memo[rows] = reduce(total) if not total.is_zero else zero
    d = memo[tuple(range(n))].as_expr()
    if not reduced:
        return d
    return _reduce_pythagoras(_collapse_terms(sp.expand(d)))


def factored_determinant(M, budget: float | None = 3.0):
    """``det M`` factored, in textbook form (``a_1 a_2 s_2``).

    Two routes, the shorter result wins: the reduced determinant of :func:`det_collapsed`, factored;
    and the plain polynomial determinant factored first, each factor then collapsed (this one
    finds products such as ``(a_3 s_3 + d_4 c_3)(a_2 c_2 + a_3 c_23 - d_4 s_23)``; it gets
    ``budget`` seconds, and is skipped for a matrix with float entries).
    """
    best = sp.factor(det_collapsed(M))
    if M.atoms(sp.Float):
        return best     # floats (URDF numbers): factoring the plain polynomial over RR only stalls
    ok, plain = run_within(budget, _factor_plain, M)
    if ok and plain is not None:
        if sp.count_ops(plain) < sp.count_ops(best):
            best = plain
    return best


def _factor_plain(M):
    d = det_collapsed(M, reduced=False)
    c, factors = sp.factor_list(d)
    out = c
    for f, e in factors:
        out *= collapse_trig(f) ** e
    return sp.factor(out)


def _canonical(expr):
    """Expanded, with every ``cos(x)^k`` (k >= 2) rewritten through ``1 - sin(x)^2``: a canonical
    form of polynomials in single-angle sines and cosines (zero is recognised exactly)."""
    e = sp.expand(sp.expand_trig(expr) if expr.has(sp.sin, sp.cos) else expr)
    for _ in range(3):
        cs = {p for p in e.atoms(sp.Pow) if isinstance(p.base, sp.cos) and p.exp.is_Integer and p.exp >= 2}
        if not cs:
            break
        e = sp.expand(e.xreplace({p: p.base ** (int(p.exp) % 2) * (1 - sp.sin(p.base.args[0]) ** 2) ** (int(p.exp) // 2)
                                  for p in cs}))
    return e
