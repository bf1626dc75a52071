"""Rule-based trigonometric simplification for printing (``c_a c_b - s_a s_b -> c_{a+b}``), and determinants."""
from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field

import sympy as sp

from ..symbolic import as_expr
from .budget import run_within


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
