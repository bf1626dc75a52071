"""How one robot's symbols print: joint variables, their rates, parameters, the trig shorthand."""
from __future__ import annotations

import re
from dataclasses import dataclass

import sympy as sp
from sympy.printing.conventions import split_super_sub
from sympy.printing.latex import LatexPrinter as _SympyLatexPrinter

from ..model import Memo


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
        # torques print as τ_<joint>; a parameter that would print like one of the robot's symbols
        # prints as its spec name in ‹ › (text) or upright (LaTeX): symbols never print alike
        self.torque_map = {tau: jn for tau, jn in zip(robot.tau_symbols, self.joints)}
        self.renamed = self._disambiguate(robot)
        self.used: dict[tuple, sp.Expr] = {}     # ("c", (1, 2)) -> cos(q1 + q2)
        self.constant_rank: dict = {}             # named constant K_j -> j: sums print K_1, K_2, ... first
        self.by_magnitude = False                 # --numeric: sums by decreasing |coefficient|
        self._memo_state = self._memo_rank = None  # what the memo below was filled under (see memo())
        self._memo = Memo(namespaces=None)

    def memo(self) -> Memo:
        """The memo of what this notation printed (``text``/``latex`` of an expression, the order of a
        sum's terms): one document prints the same elements in several formats and pieces, so each is
        printed once. Emptied when what printing depends on changes (the shorthand, ``--numeric``'s
        order, the named constants)."""
        state = (self.shorthand, self.by_magnitude, self.separator, len(self.constant_rank))
        if state != self._memo_state or self._memo_rank is not self.constant_rank:
            self._memo = Memo(namespaces=None)
            self._memo_state, self._memo_rank = state, self.constant_rank
        return self._memo

    def _disambiguate(self, robot) -> dict:
        """``{parameter: (text, latex)}`` for the parameters whose usual print is already taken."""
        taken = {jn.text(d) for jn in self.joints for d in range(3)} | {"τ_" + jn.sub for jn in self.joints}
        out = {}
        for sym in robot.parameters:
            shown = _text_name(sym.name)
            if shown in taken:
                out[sym] = (f"‹{sym.name}›", r"\mathrm{%s}" % sym.name.replace("_", r"\_"))
            taken.add(shown)
        return out

    @staticmethod
    def _joint_names(robot, style="spec") -> list[JointName]:
        """``spec``: the spec's names (``q1 -> q_1``, ``theta2 -> θ_2``), index-based ``q_i`` for long
        (URDF) names; ``textbook``: ``θ_i`` for revolute and ``d_i`` for prismatic joints (the spec's
        names when that would clash with a parameter); ``q``: ``q_i`` for every joint."""
        if style == "q":
            return [JointName(k + 1, "q", str(k + 1), one_line(j.name)) for k, j in enumerate(robot.coordinates)]
        if style == "textbook":
            names = [JointName(k + 1, "d" if j.type.value == "prismatic" else "theta", str(k + 1), one_line(j.name))
                     for k, j in enumerate(robot.coordinates)]
            taken = {str(p) for p in robot.parameters}
            if not any(f"{jn.base}{jn.sub}" in taken or f"{jn.base}_{jn.sub}" in taken for jn in names):
                return names
        names = []
        for k, j in enumerate(robot.coordinates):
            m = _SHORT_NAME.match(j.name)
            if m and "joint" not in j.name.lower():
                names.append(JointName(k + 1, m.group(1), m.group(2), one_line(j.name)))
            else:
                names.append(None)
        shown = [(jn.base, jn.sub) for jn in names if jn is not None]
        if None in names or len(set(shown)) != len(shown):
            # long (URDF) names or clashes: index-based q_i for every joint
            names = [JointName(k + 1, "q", str(k + 1), one_line(j.name)) for k, j in enumerate(robot.coordinates)]
        return names

    def term_key(self, t):
        """The textbook place of one term of a sum: by the joints its rates (``q̇_j q̇_k``, ``q̈_j``,
        ``sgn(q̇_j)``) hold, then by the joints its trigonometric factors and joint variables hold,
        then by degree, then by named constant (``K_1 + K_2 c_2² + K_3 c_2 s_2 + K_4 c_23² ...``)."""
        rates, joints, degree, sgn = [], set(), 0, 0
        for f in sp.Mul.make_args(t):
            if f.is_Number:
                continue
            base, e = f.as_base_exp()
            e = int(e) if e.is_Integer and e > 0 else 1
            if isinstance(base, (sp.sin, sp.cos)):
                joints.update(self.trig_indices(base.args[0]) or (99,))
                degree += e
            elif isinstance(base, sp.sign) and base.args[0] in self.symbol_map:
                jn, dots = self.symbol_map[base.args[0]]
                rates.append((jn.index, dots))
                sgn += 1
            elif base in self.symbol_map:
                jn, dots = self.symbol_map[base]
                if dots == 0:
                    joints.add(jn.index)
                    degree += e
                else:
                    rates += [(jn.index, dots)] * e
        rank = self.constant_rank
        const = min((rank[s] for s in t.free_symbols if s in rank), default=len(rank) + 1)
        return (tuple(sorted(rates)), tuple(sorted(joints)), degree, sgn, const)

    def order_terms(self, terms):
        """``terms`` (of a sum, in SymPy's order) in the textbook order of :meth:`term_key` (one order
        for every element of M, C q̇, g and τ) once the document names constants; by decreasing
        magnitude of the numeric coefficient when ``by_magnitude`` (``--numeric``); else as given. A
        sum with ``sgn(q̇)`` (the friction) or without trigonometric factors ends with its constant: ``F_v q̇ + F_c sgn(q̇) + F_0``.
        Memoised (:meth:`memo`)."""
        terms = tuple(terms)
        if len(terms) < 2:
            return list(terms)
        return list(self.memo().get(("order", terms), lambda: tuple(self._order_terms(terms))))

    def sum_terms(self, expr, order: str = "lex"):
        """The terms of the sum ``expr`` in print order: SymPy's ``order`` (``expr.as_ordered_terms``),
        then :meth:`order_terms`. Memoised (:meth:`memo`): every format prints, measures and breaks the
        same sums."""
        return list(self.memo().get(("terms", order, expr),
                                    lambda: tuple(self.order_terms(expr.as_ordered_terms(order=order)))))

    def _order_terms(self, terms):
        """The textbook order itself (what :meth:`order_terms` memoises) of two or more terms."""
        terms = list(terms)
        keys = [self.term_key(t) for t in terms]
        friction = any(k[3] for k in keys)
        if not (self.constant_rank or self.by_magnitude or friction):
            return terms                # a small symbolic arm: SymPy's order (Spong's I_1 + I_2 + a_1² m_2 + ...)
        if friction or not any(t.has(sp.sin, sp.cos) for t in terms):
            # the constant last: F_v q̇ + F_c sgn(q̇) + F_0, a mimic joint's 0.5 q_1 + 0.1
            keys = [(k[0] == () and k[1] == (),) + k for k in keys]
        if self.by_magnitude:
            mags = [abs(float(t.as_coeff_Mul()[0])) for t in terms]
            keys = [(-m,) + k for m, k in zip(mags, keys)]
        order = sorted(range(len(terms)), key=lambda i: keys[i])
        return [terms[i] for i in order]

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
