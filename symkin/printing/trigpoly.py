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

import sympy as sp

from ..model import Memo
from .trigmerge import SORT_KEY, factor_order, merge_all, reduce_pythagoras, size  # noqa: F401 (size: public here)

BITS = 16
FIELD = (1 << BITS) - 1
MAX_EXPONENT = 4000           # far below the 16-bit field: an exponent never spills into the next
#: cos(k q) is expanded in cos q, sin q up to this k (a polynomial of degree k); beyond it (``cos(10**100 a1)``
#: of a determinant in a1) it is kept as it is: the expansion would take k steps
MAX_MULTIPLE = 32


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
        memo = Memo(namespaces=None)
        self.work = 0
        return self._rec(sp.sympify(expr, strict=True), memo)

    def _atom(self, e) -> dict:
        kind = "x" if self.q_dependent(e) else "p"
        return {self.gen((kind, e)): 1}

    def _rec(self, e, memo):
        return memo.get(e, lambda: self._terms(e, memo))

    def _terms(self, e, memo):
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
        return r

    def _trig(self, e, memo):
        """cos / sin of ``sum k_i q_i + rest`` by the angle-addition formulas."""
        arg = e.args[0]
        multiples, rest = {}, []
        for t in sp.Add.make_args(arg):
            coeff, base = t.as_coeff_Mul()
            if base in self.qindex and coeff.is_Integer and abs(int(coeff)) <= MAX_MULTIPLE:
                multiples[self.qindex[base]] = multiples.get(self.qindex[base], 0) + int(coeff)
            elif self.q_dependent(t):
                return self._atom(e)            # cos(q1**2), cos(q1/2), cos(10**100 q1): kept as they are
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
        sp_terms = merge_all(self.sparse(terms))
        if any(e >= 2 for k in sp_terms for f, e in k if f[0] in ("c", "s")):
            sp_terms = reduce_pythagoras(sp_terms)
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
        factors = sorted((self._power(f, e) for f, e in key), key=SORT_KEY)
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
        return [(mono, c) for _, mono, c in self.split_keyed(sparse_terms)]

    def split_keyed(self, sparse_terms: dict):
        """:meth:`split` with each monomial's sparse key too: ``[(key, q-monomial, coefficient)]``."""
        groups: dict = {}
        for key, c in sparse_terms.items():
            qpart = frozenset((f, e) for f, e in key if self.is_q_factor(f))
            rest = frozenset((f, e) for f, e in key if not self.is_q_factor(f))
            groups.setdefault(qpart, []).append((rest, c))
        return [(qpart, self.term_expr(qpart), sp.Add(*[self.term_expr(rest, c) for rest, c in items]))
                for qpart, items in groups.items()]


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
