"""Rule-based trigonometric simplification for printing (``c_a c_b - s_a s_b -> c_{a+b}``), and determinants.

:func:`collapse_trig` and :func:`simplify` work on any expression (the angles are the symbols
inside its sines and cosines) with the engine of :mod:`symkin.printing.trigpoly`; ``symkin derive``
uses the robot-aware pipeline of :mod:`symkin.printing.pipeline`. Both are bounded by sizes
(terms), never by time.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import sympy as sp

from ..symbolic import as_expr
from .trigpoly import TooLarge, TrigAlgebra


def collapse_trig(expr, collect=None, max_terms: int = 4000):
    """Merge products of sines and cosines into sines and cosines of sums (see the module doc).

    ``collect`` lists symbols to group the result by (``a1 (...) + d6 (...)``). Expressions whose
    expansion has more than ``max_terms`` terms are returned unchanged.
    """
    expr = as_expr(expr)
    if not expr.has(sp.sin, sp.cos):
        return sp.factor_terms(sp.expand(expr)) if expr.free_symbols else expr
    out = _collapse(expr, max_terms)
    return expr if out is None else tidy(out, collect)


def _collapse(expr, max_terms):
    """The collapsed form of ``expr``, or None when its expansion is over ``max_terms`` terms."""
    angles = sorted({s for f in expr.atoms(sp.sin, sp.cos) for s in f.args[0].free_symbols},
                    key=sp.default_sort_key)
    alg = TrigAlgebra(angles, max_terms=max_terms)
    try:
        terms = alg.expand(expr)
        if not alg.canonical(terms):
            return sp.Integer(0)
        return alg.to_expr(alg.collapse(terms))
    except TooLarge:
        return None


def tidy(expr, collect=None):
    """The shortest of ``expr``, its common factors pulled out, and ``expr`` collected by ``collect``."""
    cands = [expr, sp.factor_terms(expr)]
    syms = [s for s in (collect or []) if expr.has(s)]
    if syms:
        cands.append(sp.collect(expr, syms))
    return min(cands, key=sp.count_ops)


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


def simplify(expr, collect=None, max_terms: int = 4000) -> Simplified:
    """:func:`collapse_trig` with a size budget; falls back to ``expr`` itself (``complete`` False)
    when its expansion has more than ``max_terms`` terms. Matrices are simplified entry by entry."""
    t0 = time.perf_counter()
    if isinstance(expr, sp.MatrixBase):
        out = sp.zeros(*expr.shape)
        complete = True
        for i in range(expr.rows):
            for j in range(expr.cols):
                r = simplify(expr[i, j], collect, max_terms)
                out[i, j] = r.value
                complete &= r.complete
        return Simplified(out, complete, time.perf_counter() - t0)
    expr = as_expr(expr)
    if not expr.has(sp.sin, sp.cos):
        return Simplified(collapse_trig(expr, collect), True, time.perf_counter() - t0)
    value = _collapse(expr, max_terms)
    if value is None:
        return Simplified(expr, False, time.perf_counter() - t0, [f"more than {max_terms} terms"])
    return Simplified(tidy(value, collect), True, time.perf_counter() - t0)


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
    out = _collapse(d, 10 ** 6)
    return d if out is None else out


def factored_determinant(M, max_terms: int = 4000):
    """``det M`` factored, in textbook form (``a_1 a_2 s_2``).

    Two routes, the shorter result wins: the reduced determinant of :func:`det_collapsed`, factored;
    and -- when that leaves a long factor -- the plain polynomial determinant factored first, each
    factor then collapsed (this one finds products such as ``(a_3 s_3 + d_4 c_3)(a_2 c_2 + a_3 c_23 -
    d_4 s_23)``). The second route is skipped for a matrix with float entries (factoring over the
    reals only stalls) and when the plain determinant has more than ``max_terms`` terms.
    """
    best = sp.factor(det_collapsed(M))
    if M.atoms(sp.Float) or max((sp.count_ops(f) for f in sp.Mul.make_args(best)), default=0) <= 20:
        return best
    plain = _factor_plain(M, max_terms)
    if plain is not None and sp.count_ops(plain) < sp.count_ops(best):
        best = plain
    return best


def _factor_plain(M, max_terms):
    d = det_collapsed(M, reduced=False)
    if len(sp.Add.make_args(d)) > max_terms:
        return None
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
