"""Named constants: the q-independent coefficients of printed expressions, named once (``K_1 = ...``).

Armstrong, Khatib & Burdick (1986) and Corke's "Puma dynamics" print each element of the PUMA's
``M``, ``C`` and ``g`` as a short sum ``I_1 + I_2 c_2^2 + ...`` with the constant combinations of the
inertial parameters named once, in a table. :class:`NamedConstants` does the same: each element is
split by trigonometric monomial (:meth:`~symkin.printing.pipeline.Form.split`), and a coefficient
that is a combination (a sum of several terms) becomes ``K_j``, or ``r K_j`` when it is a simple
multiple ``r`` (``±1, ±2, ±1/2, ...``) of a constant named before. With ``numbers`` (numeric
inertial parameters) a single-term coefficient holding a float (``0.00576 d_3``, ``0.0171365``) is
named too, so no printed coefficient mixes a number with a length; exact ones (``a_1 a_2 m_2``,
``1/2``) print where they stand. With ``drop_zero`` a combination whose value at the spec's
parameters is 0 (the UR5's ``0.3758 d_5 d_6 − 0.0309283 d_5``: its centre of mass sits at ``d_6``)
is left out with its terms and listed in :attr:`NamedConstants.vanished`. :meth:`group` names the
constants in reading order: the monomials sorted by ``order`` (the notation's textbook term order).

The hook: :meth:`NamedConstants.express` decides how a coefficient is written. Subclass it to name
coefficients after other constants -- e.g. the symbolic base parameters of the identification
(``robot.base_parameters()``): :meth:`preset` registers a constant with its definition, and
``express`` may return any combination of registered symbols. Pass the instance to
``Options(constants=...)``; the derivation lists every constant it used, with its definition and
value, in the table.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy as sp

SIMPLE_RATIOS = tuple(sorted({Fraction(p, q) * s for p in (1, 2, 3, 4) for q in (1, 2, 3, 4)
                              for s in (1, -1)}, key=lambda r: (abs(r.numerator) + r.denominator, r < 0)))
_SIMPLE_FLOATS = tuple(float(r) for r in SIMPLE_RATIOS)
REL = 1e-12
#: a combination is 0 when its value is below this fraction of the sum of its terms' sizes
ZERO_REL = 1e-10


@dataclass
class Constant:
    symbol: sp.Symbol
    definition: sp.Expr          # in the robot's parameters (symbols) and numbers
    value: float | None          # at the spec's parameter values (None: a parameter has no value)
    used: bool = False


def _coefficients(expr, expanded=False) -> dict:
    """``{parameter monomial: number}`` of a coefficient (expanded here unless ``expanded``)."""
    out = {}
    for t in sp.Add.make_args(expr if expanded else sp.expand(expr)):
        c, rest = t.as_coeff_Mul()
        out[rest] = out.get(rest, 0) + c
    return {k: v for k, v in out.items() if v != 0}


def _ratio(a: dict, b: dict, first=None, b_floats=None):
    """``r`` with ``a = r b`` term by term (to ``REL``) for a simple ``r``, else None.

    ``first``: the first of their (equal) keys in SymPy's default order, and ``b_floats``: ``b``'s
    values as floats, when the caller knows them already (the same answer, without recomputing)."""
    if a.keys() != b.keys():
        return None
    if first is None:
        first = min(a, key=sp.default_sort_key)
    if b_floats is None:
        b_floats = {k: float(v) for k, v in b.items()}
    r = float(a[first]) / b_floats[first]
    for simple, f in zip(SIMPLE_RATIOS, _SIMPLE_FLOATS):
        if abs(r - f) <= REL * abs(r):
            break
    else:
        return None
    exact = all(not isinstance(v, sp.Float) for v in list(a.values()) + list(b.values()))
    for k in a:
        x, y = a[k], b[k]
        if exact:
            if sp.Rational(simple.numerator, simple.denominator) * y != x:
                return None
        else:
            fx = float(x)
            if abs(fx - f * b_floats[k]) > REL * max(abs(fx), 1e-300):
                return None
    return sp.Rational(simple.numerator, simple.denominator)


class NamedConstants:
    """Names ``K_1, K_2, ...`` for the constant combinations in printed expressions (module doc).

    Parameters
    ----------
    values : dict Symbol -> float -- parameter values, for the value column of the table
    taken : set of str -- names already in use (the robot's symbols): the prefix avoids them
    prefix : str -- ``K`` (``K_1``), or the next free of ``K, Q, W``
    numbers : bool -- also name single-term coefficients holding a float (module doc)
    drop_zero : bool -- leave out the combinations whose value is 0 (module doc)
    order : callable(monomial) -> key, or None -- the order :meth:`group` names constants in
    """

    def __init__(self, values=None, taken=(), prefix: str = "K", numbers: bool = False, drop_zero: bool = False,
                 order=None):
        self.values = dict(values or {})
        self.numbers = numbers
        self.drop_zero = drop_zero
        self.order = order
        self.vanished: list = []         # the definitions of the combinations left out (value 0)
        taken = set(taken)
        for p in (prefix, "Q", "W", "Kc"):
            if not any(t == p or t.startswith(p + "_") or (t.startswith(p) and t[len(p):].isdigit())
                       for t in taken):
                prefix = p
                break
        self.prefix = prefix
        self.entries: list[Constant] = []
        self._by_shape: dict = {}         # frozenset of monomials -> [(constant, coefficients, as floats)]
        self._firsts: dict = {}
        self._count = 0

    # -- the hook -----------------------------------------------------------------
    def preset(self, symbol, definition, value=None) -> Constant:
        """Register a constant (e.g. a base parameter) that :meth:`express` may use."""
        c = Constant(symbol, definition, self._value(definition) if value is None else value)
        self.entries.append(c)
        shape = _coefficients(definition)
        self._by_shape.setdefault(frozenset(shape), []).append((c, shape, {k: float(v) for k, v in shape.items()}))
        return c

    def _first_key(self, shape):
        """The first monomial of ``shape`` in SymPy's default order (what :func:`_ratio` divides by)."""
        if shape not in self._firsts:
            self._firsts[shape] = min(shape, key=sp.default_sort_key)
        return self._firsts[shape]

    def express(self, coefficient):
        """``coefficient`` (an expanded sum of parameter monomials) as printed: 0 when it vanishes
        (``drop_zero``), ``r K_j`` for a combination or (``numbers``) a term holding a float (a new
        ``K_j`` when no named constant is a simple multiple of it), else the coefficient itself."""
        coefficient = sp.sympify(coefficient)
        if self.drop_zero and self._vanishes(coefficient):
            shape = _coefficients(coefficient)
            if not any(_ratio(shape, _coefficients(v)) is not None for v in self.vanished):
                self.vanished.append(coefficient)
            return sp.Integer(0)
        floats = self.numbers and bool(coefficient.atoms(sp.Float))
        if not coefficient.is_Add and not floats:
            return coefficient
        coeffs = _coefficients(coefficient, expanded=True)
        if len(coeffs) < 2 and not floats:
            return coefficient
        shape = frozenset(coeffs)
        candidates = self._by_shape.get(shape, [])
        first = self._first_key(shape) if candidates else None
        for c, known, known_floats in candidates:
            r = _ratio(coeffs, known, first, known_floats)
            if r is not None:
                c.used = True
                return r * c.symbol
        self._count += 1
        symbol = sp.Symbol(f"{self.prefix}_{self._count}", real=True)
        c = self.preset(symbol, coefficient)
        c.used = True
        return symbol

    def _vanishes(self, coefficient) -> bool:
        """Whether the value of ``coefficient`` at :attr:`values` is 0 (to ``ZERO_REL`` of its terms)."""
        if not coefficient.free_symbols:
            return False
        sizes = []
        for t in sp.Add.make_args(sp.expand(coefficient)):
            v = t.xreplace(self._float_values())
            if not v.is_number:
                return False
            sizes.append(float(v))
        scale = sum(abs(x) for x in sizes)
        return scale > 0 and abs(sum(sizes)) <= ZERO_REL * scale

    # -- use --------------------------------------------------------------------
    def group(self, form):
        """A :class:`~symkin.printing.pipeline.Form` as ``sum_m express(coefficient_m) * monomial_m``."""
        return sp.Add(*[c * mono for c, _, mono in self.group_keyed(form)])

    def group_keyed(self, form):
        """The terms of :meth:`group`: ``[(express(coefficient_m), key_m, monomial_m)]``, ``key_m`` the
        monomial's sparse key (``None`` for an unexpanded form), in the order :meth:`group` names the
        constants."""
        items = form.split_keyed()
        if self.order is not None:
            items = sorted(items, key=lambda kmc: self.order(kmc[1]))
        return [(self.express(coeff), key, mono) for key, mono, coeff in items]

    def _value(self, definition):
        v = sp.sympify(definition).xreplace(self._float_values())
        return float(v) if v.is_number else None

    def _float_values(self) -> dict:
        """``{parameter: Float(value)}`` of :attr:`values`, made once (and again if ``values`` changes)."""
        key = tuple(self.values.items())
        if getattr(self, "_floats_of", None) != key:
            self._floats_of, self._floats = key, {s: sp.Float(x) for s, x in self.values.items()}
        return self._floats

    def used(self):
        return [c for c in self.entries if c.used]

    def symbol_values(self) -> dict:
        """``{K_j: value}`` of the constants with a value (magnitudes for the round-off of C)."""
        return {c.symbol: c.value for c in self.entries if c.value is not None}

    def definitions(self) -> dict:
        return {c.symbol: c.definition for c in self.entries}
