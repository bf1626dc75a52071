"""The tool pose of ``symkin derive`` within the budget of terms, or a note that it was skipped.

SymPy multiplies the transforms of a chain as nested products and queries assumptions on every
intermediate entry: for URDF chains with general ``rpy`` origins (every entry of every ``A_i``
holding all of ``c_i``, ``s_i``, 1) ``T_0^6`` took a minute and ``T_0^12`` far longer, although each
of its elements expands to 3^12 terms that no one can read. Here the product runs in the trigonometric
polynomial arithmetic of the printing pipeline (:class:`~symkin.printing.trigpoly.TrigAlgebra`),
each step reduced modulo ``c^2 + s^2 = 1`` with float round-off below ``1e-11`` of the matrix's
magnitude dropped (as the pipeline drops it), and it stops as soon as the elements together have
more than the budget's terms (``--budget``, the pipeline's size budget). The work is bounded by sizes,
never by a clock: the same input gives the same output, skipped or not.
"""
from __future__ import annotations

import sympy as sp

from ..kinematics.forward import joint_motion
from ..printing.numbers import REL_ROUNDOFF
from ..printing.trigpoly import TooLarge, TrigAlgebra


def bounded_pose(d, link=None):
    """``T_world_link(q)`` (SymPy 4x4, the tool for ``link=None``) expanded within ``d.o.budget`` terms
    (all elements together), or ``None`` when it is over the budget. Memoised on the derivation."""
    return d.memo(("bounded_pose", link), lambda: _pose(d, link))


def _pose(d, link):
    r = d.robot
    c = r.chain(d.o.numeric)
    budget = d.o.budget
    values = {} if d.o.numeric else {s: v for s, v in r.parameters.items() if v is not None}
    alg = TrigAlgebra(r.q, list(r.qd) + list(r.qdd), values, None, max_terms=budget)
    b, offset = c.frame(link)
    path = []
    while b >= 0:
        path.append(b)
        b = c.parent[b]
    qb = c.body_values(r.q)
    try:
        T = _terms(alg, c.base)
        for i in reversed(path):
            T = _product(alg, T, _terms(alg, c.pre[i] * joint_motion(c, i, qb[i]) * c.post[i]), budget)
        T = _product(alg, T, _terms(alg, offset), budget)
    except TooLarge:
        return None
    return sp.Matrix(4, 4, [alg.dense_expr(e) if e else sp.Integer(0) for row in T for e in row])


def _terms(alg, M):
    return [[alg.expand(M[i, j]) for j in range(4)] for i in range(4)]


def _product(alg, X, Y, budget):
    out = [[None] * 4 for _ in range(4)]
    for i in range(4):
        for j in range(4):
            e: dict = {}
            for k in range(4):
                if X[i][k] and Y[k][j]:
                    e = alg.add(e, alg.mul(X[i][k], Y[k][j]))
            out[i][j] = alg.canonical(e)
    scale = max((alg.scale(e) for row in out for e in row), default=0.0)
    out = [[alg.chop(e, scale, REL_ROUNDOFF) for e in row] for row in out]
    total = sum(len(e) for row in out for e in row)
    if total > budget:
        raise TooLarge(f"{total} terms")
    return out


def skipped(d, key: str, what, reason: str):
    """Say in the document (and in the JSON, under ``skipped``) that ``what`` was not derived; the
    closing "Where the full expressions are" lists it."""
    from .document import Para
    d.doc.data.setdefault("skipped", []).append({"quantity": key, "reason": reason})
    d.add(Para([what, f" is over the size budget ({d.o.budget} terms; {reason}; raise it with --budget): "
                      "not derived here."]))


__all__ = ["bounded_pose", "skipped"]
