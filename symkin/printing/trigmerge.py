"""Merging the terms of a trigonometric polynomial into sines and cosines of sums of angles.

Terms are ``{frozenset of (factor, exponent): coefficient}`` (:meth:`TrigAlgebra.sparse
<symkin.printing.trigpoly.TrigAlgebra.sparse>`); a factor is ``("c", angle)`` / ``("s", angle)``
with ``angle`` a sorted tuple of joint indices, or ``("g", generator index)``. The rules:
``C c_x c_y - C s_x s_y -> C c_{x+y}`` and ``C s_x c_y + C c_x s_y -> C s_{x+y}`` for disjoint
angles, the differences for nested ones (``c_23 c_3 + s_23 s_3 -> c_2``), and ``X s^2 + X c^2 -> X``;
then ``c_x^2 = 1 - s_x^2`` per angle where that is shorter. Loops run in an order fixed by the
terms (never by hashes).
"""
from __future__ import annotations

from fractions import Fraction
from functools import cmp_to_key, lru_cache

import sympy as sp

SORT_KEY = cmp_to_key(sp.Basic.compare)


def factor_order(fe):
    f, _ = fe
    return (0, len(f[1]), f[1], f[0]) if f[0] in ("c", "s") else (1, f[1])


_TRIGS: dict = {}


def _trig(key):
    t = _TRIGS.get(key)
    if t is None:
        if len(_TRIGS) > 200000:
            _TRIGS.clear()
        t = _TRIGS[key] = sorted(((f, e) for f, e in key if f[0] in ("c", "s")), key=factor_order)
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


def merge_all(terms: dict) -> dict:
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


def reduce_pythagoras(terms: dict) -> dict:
    """Use ``c_x^2 = 1 - s_x^2`` (or ``s_x^2 = 1 - c_x^2``) per angle where that makes the terms shorter."""
    best, best_size = terms, size(terms)
    angles = sorted({f[1] for k in terms for f, _ in k if f[0] in ("c", "s")}, key=lambda a: (len(a), a))
    for x in angles:
        for a, b in ((("c", x), ("s", x)), (("s", x), ("c", x))):
            if not any(dict(k).get(a, 0) >= 2 for k in best):
                continue
            cand = merge_all(_substitute_square(best, a, b))
            s = size(cand)
            if s < best_size:
                best, best_size = cand, s
    return best
