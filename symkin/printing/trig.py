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

from ..sympy_helpers import as_expr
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


def tidy(expr, collect=(), max_ops: int = 400):
    """The shortest of ``expr``, its common factors pulled out, and ``expr`` collected by ``collect``
    (``a_1 (...) + d_6 (...)``); ``expr`` itself when it has more than ``max_ops`` operations (SymPy's
    collect would be slow). The last step of :func:`collapse_trig` and of ``symkin derive``'s pipeline."""
    ops = sp.count_ops(expr)
    if ops > max_ops:
        return expr
    if not expr.is_Add:
        return sp.factor_terms(expr)
    cands = [sp.factor_terms(expr)]
    syms = [s for s in (collect or ()) if expr.has(s)]
    if syms:
        cands.append(sp.collect(expr, syms))
    best = expr                    # the first of the shortest, as min() over [expr, *cands] (ops counted once)
    for c in cands:
        n = sp.count_ops(c)
        if n < ops:
            best, ops = c, n
    return best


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


def det_collapsed(M, reduced: bool = True, max_terms: int = 10 ** 5):
    """``det M`` of a matrix of polynomials in sines and cosines, small and exact.

    Laplace expansion over memoised minors in the polynomial arithmetic of
    :class:`~symkin.printing.trigpoly.TrigAlgebra`, each minor reduced modulo ``c_x^2 + s_x^2 = 1``
    (float round-off below ``1e-12`` of the largest coefficient dropped), then the result collapsed
    into sines and cosines of sums. ``reduced=False``: the plain polynomial (for factoring).
    Raises :class:`~symkin.printing.trigpoly.TooLarge` past ``max_terms`` terms.
    """
    from itertools import combinations
    n = M.rows
    if n != M.cols:
        raise ValueError("det of a non-square matrix")
    angles = sorted({s for f in M.atoms(sp.sin, sp.cos) for s in f.args[0].free_symbols}, key=sp.default_sort_key)
    alg = TrigAlgebra(angles, max_terms=max_terms)
    P = [[alg.expand(M[i, j]) for j in range(n)] for i in range(n)]
    scale = max((abs(float(c)) for row in P for e in row for c in e.values()), default=1.0)

    def reduce(p):
        if not reduced:
            return p
        return {m: c for m, c in alg.canonical(p).items()
                if not (isinstance(c, float) and abs(c) < 1e-12 * scale ** n)}

    minors = {(): {0: 1}}
    for k in range(1, n + 1):
        col = k - 1
        for rows in combinations(range(n), k):
            total: dict = {}
            for pos, r in enumerate(rows):
                e = P[r][col]
                m = minors.get(rows[:pos] + rows[pos + 1:])
                if not e or not m:
                    continue
                total = alg.add(total, alg.mul(e, m), -1 if (pos + col) % 2 else 1)   # along the last column
            minors[rows] = reduce(total)
    d = minors[tuple(range(n))]
    if not reduced:
        return alg.dense_expr(d)
    return alg.to_expr(alg.collapse(d)) if d else sp.Integer(0)


#: the most terms a determinant (reduced, or plain for the second route) may have to be factored
FACTOR_TERMS = 1500


def factored_determinant(M, max_terms: int = 4000):
    """``det M`` factored, in textbook form (``a_1 a_2 s_2``).

    Two routes, the shorter result wins: the reduced determinant of :func:`det_collapsed`, factored;
    and -- when that leaves a long factor -- the plain polynomial determinant factored first, each
    factor then collapsed (this one finds products such as ``(a_3 s_3 + d_4 c_3)(a_2 c_2 + a_3 c_23 -
    d_4 s_23)``). The second route is skipped for a matrix with float entries (factoring over the
    reals only stalls) and when the plain determinant has more than ``max_terms`` (at most
    :data:`FACTOR_TERMS`) terms; a reduced determinant of more than :data:`FACTOR_TERMS` terms is
    returned unfactored. Raises :class:`~symkin.printing.trigpoly.TooLarge` when the Laplace
    expansion itself is over ``max_terms`` terms.
    """
    best = det_collapsed(M, max_terms=max_terms)
    if len(sp.Add.make_args(best)) > FACTOR_TERMS:
        return best                     # SymPy's factoring would take minutes: printed as it is
    best = sp.factor(best)
    if M.atoms(sp.Float) or max((sp.count_ops(f) for f in sp.Mul.make_args(best)), default=0) <= 20:
        return best
    plain = _factor_plain(M, min(max_terms, FACTOR_TERMS))
    if plain is not None and sp.count_ops(plain) < sp.count_ops(best):
        best = plain
    return best


def _factor_plain(M, max_terms):
    try:
        d = det_collapsed(M, reduced=False, max_terms=max_terms)
    except TooLarge:
        return None
    c, factors = sp.factor_list(d)
    out = c
    for f, e in factors:
        out *= collapse_trig(f) ** e
    return sp.factor(out)
