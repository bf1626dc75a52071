"""Trigonometric polynomials of the joint angles: the engine of the textbook simplification.

What the kinematics and the recursive dynamics give is a sum of products of sines and cosines
of joint angles, joint variables and rates, and parameters. :class:`TrigAlgebra` expands such an
expression into terms ``coefficient * monomial`` in plain Python (no SymPy ``expand``), with exact
(``int``, ``Fraction``) or float coefficients, and then

* :meth:`TrigAlgebra.collapse` merges ``c_a c_b - s_a s_b -> c_{a+b}``, ``s_a c_b + c_a s_b -> s_{a+b}``
  and ``s_a^2 + c_a^2 -> 1`` (the angles of parallel joints add up: ``c_23``, ``s_234``), and uses
  ``c^2 = 1 - s^2`` per angle where that is shorter;
* :meth:`TrigAlgebra.canonical` reduces modulo ``c_i^2 + s_i^2 = 1`` to a unique form, so that zero
  is recognised exactly and float round-off is measured against the expression's magnitude.

Work is bounded by *sizes*, not by a clock: a product of more than ``max_products`` term pairs or
a result of more than ``max_terms`` terms raises :class:`TooLarge`. The same input therefore
always gives the same output, on any machine and under any load. Every loop runs in an order
fixed by the expression itself (never by hashes), so the result does not depend on
``PYTHONHASHSEED`` either.

Monomials are Python integers: the exponent of generator ``k`` is held in bits
``[16 k, 16 k + 16)``, so multiplying monomials is adding integers.
"""
from __future__ import annotations

from fractions import Fraction
from functools import cmp_to_key, lru_cache

import sympy as sp

BITS = 16
FIELD = (1 << BITS) - 1
MAX_EXPONENT = 4000           # far below the 16-bit field: an exponent never spills into the next


class TooLarge(Exception):
    """An expansion would exceed the term budget (the expression is left as it is)."""


def _number(e):
    """A SymPy rational or float as a Python number (``None`` for other numbers: pi, sqrt(2))."""
    if e.is_Integer:
        return int(e)
    if e.is_Rational:
        return Fraction(int(e.p), int(e.q))
    if e.is_Float:
        return float(e)
    return None


def to_sympy_number(c):
    if isinstance(c, bool):
        raise TypeError(c)
    if isinstance(c, int):
        return sp.Integer(c)
    if isinstance(c, Fraction):
        return sp.Rational(c.numerator, c.denominator)
    return sp.Float(c)


def _is_zero(c) -> bool:
    return c == 0


class TrigAlgebra:
    """Expansion and trigonometric collapse for the expressions of one robot.

    Parameters
    ----------
    q : sequence of Symbol -- the joint variables (angles of revolute joints, lengths of prismatic ones)
    rates : sequence of Symbol -- other q-dependent variables kept polynomial (q̇, q̈)
    values : dict Symbol -> float, optional -- parameter values, for the magnitude of terms
    max_terms, max_products, max_work : int -- the size budget of one expansion: terms of any
        intermediate result, term pairs of one product, term pairs of all products together

    angles : list of tuples of joint indices, optional -- the angles to expand in: ``(1, 2)`` is
        ``q_2 + q_3`` (0-based indices); a basis, each joint angle an integer combination of them.
        The absolute angles of parallel joints (``q_2, q_2 + q_3``) give the textbook's ``c_23``
        directly. Default: the joint angles themselves.

    Generators (``self.gens``, one per bit field) are keys:
    ``("c", angle)`` / ``("s", angle)`` cos / sin of a basis angle; ``("v", symbol)`` a joint
    variable or rate appearing polynomially; ``("p", expr)`` a q-free atom (a parameter, ``cos(alpha)``
    of a symbolic parameter, ``pi``, ``1/m``); ``("x", expr)`` any other q-dependent atom
    (``sign(q̇_1)``), kept as it is.
    """

    def __init__(self, q, rates=(), values=None, angles=None, max_terms: int = 20000,
                 max_products: int = 3_000_000, max_work: int = 30_000_000):
        self.q = list(q)
        self.qindex = {s: k for k, s in enumerate(self.q)}
        self.angles, self._inverse = _angle_basis(len(self.q), angles)
        self.qset = set(self.q) | set(rates)
        self.values = dict(values or {})
        self.max_terms = max_terms
        self.max_products = max_products
        self.max_work = max_work
        self.work = 0
        self.gens: list = []
        self._gen_index: dict = {}
        self._powers: dict = {}

    # ------------------------------------------------------------------ generators
    def gen(self, key) -> int:
        """The monomial (an int) of generator ``key`` to the first power."""
        k = self._gen_index.get(key)
        if k is None:
            k = len(self.gens)
            self.gens.append(key)
            self._gen_index[key] = k
        return 1 << (BITS * k)

    def exponents(self, mono: int):
        """``[(generator index, exponent)]`` of a monomial, by generator index."""
        out = []
        k = 0
        while mono:
            e = mono & FIELD
            if e:
                out.append((k, e))
            mono >>= BITS
            k += 1
        return out

    def q_dependent(self, atom) -> bool:
        return bool(atom.free_symbols & self.qset)

    # ------------------------------------------------------------------ arithmetic
    def _check(self, n):
        if n > self.max_terms:
            raise TooLarge(f"more than {self.max_terms} terms")

    def add(self, a: dict, b: dict, scale=1) -> dict:
        out = dict(a)
        for m, c in b.items():
            v = out.get(m, 0) + scale * c
            if _is_zero(v):
                out.pop(m, None)
            else:
                out[m] = v
        self._check(len(out))
        return out

    def mul(self, a: dict, b: dict) -> dict:
        pairs = len(a) * len(b)
        self.work += pairs
        if pairs > self.max_products or self.work > self.max_work:
            raise TooLarge(f"a product of {len(a)} by {len(b)} terms")
        if len(a) < len(b):
            a, b = b, a
        out: dict = {}
        get = out.get
        for mb, cb in b.items():
            for ma, ca in a.items():
                m = ma + mb
                out[m] = get(m, 0) + ca * cb
        out = {m: c for m, c in out.items() if not _is_zero(c)}
        self._check(len(out))
        return out

    def power(self, a: dict, n: int) -> dict:
        if len(a) == 1:
            (m, c), = a.items()
            return {m * n: c ** n}
        out = {0: 1}
        for _ in range(n):
            out = self.mul(out, a)
        return out

    # ------------------------------------------------------------------ SymPy -> terms
    def expand(self, expr) -> dict:
        """``expr`` as ``{monomial: coefficient}``; raises :class:`TooLarge` past the budget."""
        memo: dict = {}
        self.work = 0
        return self._rec(sp.sympify(expr), memo)

    def _atom(self, e) -> dict:
        kind = "x" if self.q_dependent(e) else "p"
        return {self.gen((kind, e)): 1}

    def _rec(self, e, memo):
        r = memo.get(e)
        if r is not None:
            return r
        if e.is_Number:
            v = _number(e)
            r = ({} if v == 0 else {0: v}) if v is not None else self._atom(e)
        elif e.is_Symbol:
            r = {self.gen(("v", e) if e in self.qset else ("p", e)): 1}
        elif e.is_Add:
            r = {}
            for a in e.args:
                r = self.add(r, self._rec(a, memo))
        elif e.is_Mul:
            r = {0: 1}
            for a in e.args:
                r = self.mul(r, self._rec(a, memo))
                if not r:
                    break
        elif e.is_Pow and e.exp.is_Integer and e.exp > 0:
            if int(e.exp) > MAX_EXPONENT:
                raise TooLarge("exponent")
            r = self.power(self._rec(e.base, memo), int(e.exp))
        elif isinstance(e, (sp.cos, sp.sin)) and self.q_dependent(e.args[0]):
            r = self._trig(e, memo)
        else:
            r = self._atom(e)
        memo[e] = r
        return r

    def _trig(self, e, memo):
        """cos / sin of ``sum k_i q_i + rest`` by the angle-addition formulas."""
        arg = e.args[0]
        multiples, rest = {}, []
        for t in sp.Add.make_args(arg):
            coeff, base = t.as_coeff_Mul()
            if base in self.qindex and coeff.is_Integer:
                multiples[self.qindex[base]] = multiples.get(self.qindex[base], 0) + int(coeff)
            elif self.q_dependent(t):
                return self._atom(e)            # cos(q1**2), cos(q1/2): kept as they are
            else:
                rest.append(t)
        in_basis = {}
        for i, k in multiples.items():          # q_i = sum_j L_ij phi_j
            for j, l in self._inverse[i]:
                in_basis[j] = in_basis.get(j, 0) + k * l
        C, S = {0: 1}, {}                       # cos and sin of the angle so far
        for j in sorted(in_basis):
            k = in_basis[j]
            if k == 0:
                continue
            ck, sk = self._multiple(self.angles[j], abs(k))
            if k < 0:
                sk = {m: -c for m, c in sk.items()}
            C, S = self.add(self.mul(C, ck), self.mul(S, sk), -1), self.add(self.mul(S, ck), self.mul(C, sk))
        if rest:
            r = sp.Add(*rest)
            cr, sr = self._rec(sp.cos(r), memo), self._rec(sp.sin(r), memo)
            C, S = self.add(self.mul(C, cr), self.mul(S, sr), -1), self.add(self.mul(S, cr), self.mul(C, sr))
        return C if isinstance(e, sp.cos) else S

    def _multiple(self, angle, k):
        """cos(k phi), sin(k phi) of a basis angle as polynomials in its cosine and sine."""
        c, s = {self.gen(("c", angle)): 1}, {self.gen(("s", angle)): 1}
        C, S = c, s
        for _ in range(k - 1):
            C, S = self.add(self.mul(C, c), self.mul(S, s), -1), self.add(self.mul(S, c), self.mul(C, s))
        return C, S

    # ------------------------------------------------------------------ canonical form
    def canonical(self, terms: dict) -> dict:
        """Reduced modulo ``c_i^2 + s_i^2 = 1`` (no ``c_i`` above the first power): a unique form."""
        cos_fields = [(k, key) for k, key in enumerate(self.gens) if key[0] == "c"]
        out = dict(terms)
        for k, key in cos_fields:
            shift = BITS * k
            s_unit = self.gen(("s", key[1]))
            changed = True
            while changed:
                changed = False
                for m in [m for m in out if (m >> shift) & FIELD >= 2]:
                    if m not in out:            # cancelled by an earlier rewrite of this sweep
                        continue
                    c = out.pop(m)
                    base = m - (2 << shift)
                    for mm, cc in ((base, c), (base + 2 * s_unit, -c)):
                        v = out.get(mm, 0) + cc
                        if _is_zero(v):
                            out.pop(mm, None)
                        else:
                            out[mm] = v
                    changed = True
            self._check(len(out))
        return out

    # ------------------------------------------------------------------ magnitudes, round-off
    def magnitude(self, mono: int, coeff) -> float:
        """``|coeff| * prod |value|^e`` over the q-free atoms that have a value (trig, rates: 1)."""
        v = abs(float(coeff))
        for k, e in self.exponents(mono):
            key = self.gens[k]
            if key[0] == "p":
                x = self.values.get(key[1])
                if x is None and key[1].is_number:
                    x = float(key[1])
                if x is not None and x != 0:
                    v *= abs(float(x)) ** e
        return v

    def sparse_magnitude(self, key, coeff) -> float:
        v = abs(float(coeff))
        for f, e in key:
            if f[0] == "g" and self.gens[f[1]][0] == "p":
                atom = self.gens[f[1]][1]
                x = self.values.get(atom)
                if x is None and atom.is_number:
                    x = float(atom)
                if x is not None and x != 0:
                    v *= abs(float(x)) ** e
        return v

    def chop_sparse(self, terms: dict, scale: float, rel: float) -> dict:
        tol = rel * scale
        return {k: c for k, c in terms.items()
                if not (isinstance(c, float) and self.sparse_magnitude(k, c) < tol)}

    def scale(self, terms: dict) -> float:
        return max((self.magnitude(m, c) for m, c in terms.items()), default=0.0)

    def chop(self, terms: dict, scale: float, rel: float) -> dict:
        """Drop float terms whose magnitude is below ``rel * scale`` (round-off of cancelled terms)."""
        tol = rel * scale
        return {m: c for m, c in terms.items()
                if not (isinstance(c, float) and self.magnitude(m, c) < tol)}

    # ------------------------------------------------------------------ collapse
    def sparse(self, terms: dict):
        """Terms as ``{frozenset of (factor, exponent): coefficient}``; a factor is ``("c", angle)`` /
        ``("s", angle)`` with ``angle`` a sorted tuple of joint indices, or ``("g", generator index)``."""
        out = {}
        for m in sorted(terms):
            fac = []
            for k, e in self.exponents(m):
                key = self.gens[k]
                fac.append((key if key[0] in ("c", "s") else ("g", k), e))
            out[frozenset(fac)] = terms[m]
        return out

    def collapse(self, terms: dict) -> dict:
        """The merged (textbook) form of expanded ``terms``, as sparse terms (see :meth:`sparse`)."""
        sp_terms = _merge_all(self.sparse(terms))
        if any(e >= 2 for k in sp_terms for f, e in k if f[0] in ("c", "s")):
            sp_terms = _reduce_pythagoras(sp_terms)
        return sp_terms

    # ------------------------------------------------------------------ terms -> SymPy
    def factor_expr(self, f):
        if f[0] in ("c", "s"):
            angle = sp.Add(*[self.q[i] for i in f[1]])
            return sp.cos(angle) if f[0] == "c" else sp.sin(angle)
        key = self.gens[f[1]]
        return key[1]

    def depends_on(self, f, k: int) -> bool:
        """Whether sparse factor ``f`` depends on joint variable ``k`` (0-based)."""
        if f[0] in ("c", "s"):
            return k in f[1]
        return self.q[k] in self.gens[f[1]][1].free_symbols

    def is_q_factor(self, f) -> bool:
        return f[0] in ("c", "s") or self.gens[f[1]][0] in ("v", "x")

    def term_expr(self, key, coeff=1):
        """``coeff * prod factor**e`` as SymPy builds it, without SymPy's flattening (the factors
        are distinct bases, so the canonical product is just their canonical order)."""
        factors = sorted((self._power(f, e) for f, e in key), key=_SORT)
        c = to_sympy_number(coeff)
        bases = [x.base if x.is_Pow else x for x in factors]
        if len(set(bases)) < len(bases) or any(not x.is_commutative or x.is_Number or x.is_Mul for x in factors):
            return c * sp.Mul(*factors)
        args = factors if c == 1 else [c] + factors
        if not args:
            return c
        if len(args) == 1:
            return args[0]
        return sp.Mul._from_args(args, True)

    def _power(self, f, e):
        key = (f, e)
        p = self._powers.get(key)
        if p is None:
            p = self._powers[key] = self.factor_expr(f) ** e
        return p

    def to_expr(self, sparse_terms: dict):
        return sp.Add(*[self.term_expr(k, c) for k, c in sparse_terms.items()])

    def dense_expr(self, terms: dict):
        return self.to_expr(self.sparse(terms))

    def split(self, sparse_terms: dict):
        """``[(q-monomial, coefficient)]``: the terms grouped by their q-dependent factors (trig
        functions, joint variables and rates), each coefficient a SymPy expression free of q,
        in the order the monomials first appear."""
        groups: dict = {}
        for key, c in sparse_terms.items():
            qpart = frozenset((f, e) for f, e in key if self.is_q_factor(f))
            rest = frozenset((f, e) for f, e in key if not self.is_q_factor(f))
            groups.setdefault(qpart, []).append((rest, c))
        return [(self.term_expr(qpart), sp.Add(*[self.term_expr(rest, c) for rest, c in items]))
                for qpart, items in groups.items()]


_SORT = cmp_to_key(sp.Basic.compare)


def _factor_order(fe):
    f, _ = fe
    return (0, len(f[1]), f[1], f[0]) if f[0] in ("c", "s") else (1, f[1])


# ---------------------------------------------------------------------------- merging
_TRIGS: dict = {}


def _trig(key):
    t = _TRIGS.get(key)
    if t is None:
        if len(_TRIGS) > 200000:
            _TRIGS.clear()
        t = _TRIGS[key] = sorted(((f, e) for f, e in key if f[0] in ("c", "s")), key=_factor_order)
    return t


_DICTS: dict = {}


def _with(key, changes):
    """``key`` with exponents changed by ``changes`` ({factor: delta})."""
    d = _DICTS.get(key)
    if d is None:
        if len(_DICTS) > 200000:
            _DICTS.clear()
        d = _DICTS[key] = dict(key)
    rem, add = [], []
    for f, de in changes.items():
        e = d.get(f, 0)
        if e:
            rem.append((f, e))
        if e + de:
            add.append((f, e + de))
    return key.difference(rem).union(add)


def _coeff_equal(a, b) -> bool:
    if a == b:
        return True
    if isinstance(a, float) or isinstance(b, float):
        fa, fb = float(a), float(b)
        return abs(fa - fb) <= 1e-12 * max(abs(fa), abs(fb), 1e-300)
    return False


class _Merger:
    """The terms being merged, indexed by *signature*: the non-trigonometric factors and, per angle,
    the total degree of its cosine and sine. Every rule pairs two terms of one signature (it swaps
    cosines and sines of the same angles), so a term alone in its signature is skipped at once."""

    _sig: dict = {}            # shared: keys recur across merges

    def __init__(self, terms):
        self.terms = dict(terms)
        self.buckets: dict = {}
        if len(self._sig) > 200000:
            self._sig.clear()
        for k in self.terms:
            self.buckets.setdefault(self.sig(k), set()).add(k)

    def sig(self, k):
        s = self._sig.get(k)
        if s is None:
            d = {}
            for f, e in k:
                f2 = ("t", f[1]) if f[0] in ("c", "s") else f
                d[f2] = d.get(f2, 0) + e
            s = self._sig[k] = frozenset(d.items())
        return s

    def remove(self, k):
        del self.terms[k]
        self.buckets[self.sig(k)].discard(k)

    def put(self, k, c, touched):
        v = self.terms.get(k, 0) + c
        if v == 0 or (isinstance(v, float) and abs(v) < 1e-300):
            if k in self.terms:
                self.remove(k)
        else:
            if k not in self.terms:
                self.buckets.setdefault(self.sig(k), set()).add(k)
            self.terms[k] = v
            touched.append(k)

    def try_merge(self, k, touched) -> bool:
        """One rule on term ``k`` (Pythagoras, or an angle sum with a partner term); True when applied.
        The term the rule writes to is appended to ``touched``."""
        if len(self.buckets[self.sig(k)]) < 2:
            return False
        terms = self.terms
        c = terms[k]
        trig = _trig(k)
        present = {f for kk in self.buckets[self.sig(k)] if kk != k for f, _ in kk}
        for f, e in trig:                       # X s^2 + X c^2 -> X
            if e >= 2:
                other = ("s" if f[0] == "c" else "c", f[1])
                k2 = _with(k, {f: -2, other: 2})
                if k2 in terms and _coeff_equal(terms[k2], c):
                    self.remove(k)
                    self.remove(k2)
                    self.put(_with(k, {f: -2}), c, touched)
                    return True
        for i, (f1, _) in enumerate(trig):
            for f2, _ in trig[i + 1:]:
                rule = _pair_rule(f1, f2)
                if rule is None:
                    continue
                partner, sign, result, rsign = rule
                if partner[0] not in present or partner[1] not in present:
                    continue
                k2 = _with(k, {f1: -1, f2: -1, partner[0]: 1, partner[1]: 1})
                if k2 != k and k2 in terms and _coeff_equal(terms[k2], sign * c):
                    self.remove(k)
                    self.remove(k2)
                    self.put(_with(k, {f1: -1, f2: -1, result: 1}), rsign * c, touched)
                    return True
        return False


@lru_cache(maxsize=100000)
def _pair_rule(f1, f2):
    """``(partner factors, partner sign, result factor, result sign)`` for the term ``C f1 f2``:
    when ``sign * C partner`` is a term too, the two are ``rsign * C result``. Sums of disjoint
    angles and differences of nested ones (``c_23 c_3 + s_23 s_3 = c_2``); nothing else, so that
    every angle stays a sum of distinct joint angles."""
    x, y = f1[1], f2[1]
    kinds = f1[0] + f2[0]
    sx, sy = set(x), set(y)
    if not sx & sy:
        xy = tuple(sorted(x + y))
        if kinds == "cc":                    # C c_x c_y - C s_x s_y -> C c_{x+y}
            return (("s", x), ("s", y)), -1, ("c", xy), 1
        if kinds == "ss":                    # C s_x s_y - C c_x c_y -> -C c_{x+y}
            return (("c", x), ("c", y)), -1, ("c", xy), -1
        partner = (("c", x), ("s", y)) if f1[0] == "s" else (("s", x), ("c", y))
        return partner, 1, ("s", xy), 1      # C s_x c_y + C c_x s_y -> C s_{x+y}
    if sy < sx or sx < sy:
        if sx < sy:                          # make x the larger angle
            f1, f2, x, y, sx, sy = f2, f1, y, x, sy, sx
            kinds = kinds[::-1]
        d = tuple(sorted(sx - sy))
        if kinds == "cc":                    # C c_x c_y + C s_x s_y -> C c_{x-y}
            return (("s", x), ("s", y)), 1, ("c", d), 1
        if kinds == "ss":
            return (("c", x), ("c", y)), 1, ("c", d), 1
        if kinds == "sc":                    # C s_x c_y - C c_x s_y -> C s_{x-y}
            return (("c", x), ("s", y)), -1, ("s", d), 1
        return (("s", x), ("c", y)), -1, ("s", d), -1    # C c_x s_y - C s_x c_y -> -C s_{x-y}
    return None


def _merge_all(terms: dict) -> dict:
    """Apply the rules until none applies. The rules are symmetric (a pair is found from either
    term), so after the first sweep only the terms a merge wrote to need another look."""
    m = _Merger(terms)
    todo = list(m.terms)
    while todo:
        touched: list = []
        for k in todo:
            if k in m.terms and _trig(k):
                m.try_merge(k, touched)
        todo = touched
    return m.terms


def size(terms: dict) -> int:
    """Operation count of sparse terms as SymPy's ``count_ops`` would see them (about)."""
    n = max(len(terms) - 1, 0)
    for k, c in terms.items():
        n += len(k) - (1 if c in (1, -1) and k else 0) + sum(1 for _, e in k if e > 1)
        if c != 1 and k and (isinstance(c, Fraction) or c < 0):
            n += 1
    return n


def _add_to(out, k, c):
    v = out.get(k, 0) + c
    if v == 0 or (isinstance(v, float) and abs(v) < 1e-300):
        out.pop(k, None)
    else:
        out[k] = v


def _substitute_square(terms: dict, f, other) -> dict:
    """``f^k -> f^(k mod 2) (1 - other^2)^(k div 2)`` in every term."""
    out: dict = {}
    for k, c in terms.items():
        e = dict(k).get(f, 0)
        if e < 2:
            _add_to(out, k, c)
            continue
        n = e // 2
        base = _with(k, {f: -2 * n})
        binom = 1
        for j in range(n + 1):             # (1 - o^2)^n = sum_j C(n, j) (-1)^j o^(2j)
            _add_to(out, _with(base, {other: 2 * j}) if j else base, c * binom * (-1) ** j)
            binom = binom * (n - j) // (j + 1)
    return out


def _reduce_pythagoras(terms: dict) -> dict:
    """Use ``c_x^2 = 1 - s_x^2`` (or ``s_x^2 = 1 - c_x^2``) per angle where that makes the terms shorter."""
    best, best_size = terms, size(terms)
    angles = sorted({f[1] for k in terms for f, _ in k if f[0] in ("c", "s")}, key=lambda a: (len(a), a))
    for x in angles:
        for a, b in ((("c", x), ("s", x)), (("s", x), ("c", x))):
            if not any(dict(k).get(a, 0) >= 2 for k in best):
                continue
            cand = _merge_all(_substitute_square(best, a, b))
            s = size(cand)
            if s < best_size:
                best, best_size = cand, s
    return best


def _angle_basis(n, angles):
    """``(angles, inverse)``: the basis (default the joint angles) and each joint angle in it,
    ``inverse[i] = [(j, L_ij)]`` with ``q_i = sum_j L_ij phi_j`` (integers; the basis must be unimodular)."""
    if angles is None:
        angles = [(i,) for i in range(n)]
    angles = [tuple(sorted(a)) for a in angles]
    A = sp.Matrix(len(angles), n, lambda j, i: 1 if i in angles[j] else 0)    # phi = A q
    if A.shape != (n, n) or A.det() not in (1, -1):
        raise ValueError(f"angles {angles}: not a unimodular basis of the {n} joint angles")
    L = A.inv()                                                               # q = L phi
    inverse = [[(j, int(L[i, j])) for j in range(n) if L[i, j] != 0] for i in range(n)]
    return angles, inverse
