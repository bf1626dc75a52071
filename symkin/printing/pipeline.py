"""The fixed simplification pipeline of ``symkin derive``: every printed expression goes through it.

For one expression:

1. expand it (:class:`~symkin.printing.trigpoly.TrigAlgebra`) in the joint angles, and -- when the
   arm has parallel joints -- in their absolute angles too (``q_2, q_2 + q_3``: the textbook's ``c_23``);
2. reduce it modulo ``c^2 + s^2 = 1``: zero is recognised exactly, and float round-off below
   ``1e-11`` of the expression's magnitude (the terms' sizes at the spec's parameter values) is
   dropped;
3. collapse each expansion into sums of angles, and keep the shortest (ties: the first);
4. integer-valued floats become integers.

Nothing is timed: the expansion has a budget of terms (``max_terms``), and an expression over it
is returned as it was (cleaned), marked incomplete. The output is a function of the input alone.
"""
from __future__ import annotations

import random
from dataclasses import dataclass

import sympy as sp

from ..sympy_helpers import as_expr
from .numbers import REL_ROUNDOFF, clean

from .trigpoly import TooLarge, TrigAlgebra, size

DEFAULT_TERMS = 8000


@dataclass
class Form:
    """An expression in its printed form.

    ``value`` (SymPy) equals the input up to the dropped round-off; ``terms`` and ``algebra`` are its
    sparse terms (for grouping by trigonometric monomial), ``None`` when it was not expanded
    (``complete`` False, ``note`` says why). :meth:`of_terms` makes a form whose ``value`` is built
    from its terms on first use (a form printed in named constants never needs it)."""
    value: sp.Expr
    terms: dict | None = None
    algebra: TrigAlgebra | None = None
    complete: bool = True
    note: str = ""
    #: ``[(coefficient, monomial key)]`` when the form was printed grouped into named constants
    #: (``sum coefficient * monomial``, :meth:`NamedConstants.group_keyed`), for :meth:`grouped_derivative`
    grouped: list | None = None

    @classmethod
    def of_terms(cls, terms: dict, algebra: TrigAlgebra) -> "Form":
        """The form of sparse ``terms``; its ``value`` (cleaned) is made when first read."""
        f = cls(None, terms, algebra)
        del f.value                     # the instance attribute: reads go to __getattr__ until it is made
        return f

    def __getattr__(self, name):
        if name != "value" or "terms" not in self.__dict__:
            raise AttributeError(name)
        v = self.__dict__["value"] = clean(self.algebra.to_expr(self.terms), scale=0.0)
        return v

    @property
    def size(self) -> int:
        """Operations (about SymPy's ``count_ops``)."""
        return size(self.terms) if self.terms is not None else sp.count_ops(self.value)

    @property
    def length(self) -> int:
        """Terms (of the unexpanded value: its top-level terms)."""
        return len(self.terms) if self.terms is not None else len(sp.Add.make_args(self.value))

    def derivative_terms(self, k: int) -> int:
        """About how many terms ``d/dq_k`` of the grouped form has: one per factor holding ``q_k`` of
        each distinct trigonometric monomial (an estimate, before any merging)."""
        if self.terms is None:
            return self.length
        alg = self.algebra
        seen = {}
        for key in self.terms:
            qpart = frozenset((f, e) for f, e in key if alg.is_q_factor(f))
            if qpart not in seen:
                seen[qpart] = sum(1 for f, _ in qpart if alg.depends_on(f, k))
        return sum(seen.values())

    def derivative(self, k: int, qk):
        """``d/dq_k`` of the form (SymPy), factor by factor of its sparse terms: ``d c_A = −m s_A``,
        ``d s_A = m c_A`` for an angle ``A`` holding ``q_k`` ``m`` times, the power rule for ``q_k``
        itself; cheap next to ``sympy.diff`` of the tidied value (no chain rule through nested
        products). ``None`` when a factor is another function of ``q_k`` (then differentiate the value)."""
        if self.terms is None:
            return None
        alg = self.algebra
        out: dict = {}
        for key, c in self.terms.items():
            factors = dict(key)
            for f, e in key:
                if f[0] in ("c", "s"):
                    m = f[1].count(k)
                    if not m:
                        continue
                    partner = ("s" if f[0] == "c" else "c", f[1])
                    coef = (-1 if f[0] == "c" else 1) * m * e
                else:
                    gen = alg.gens[f[1]]
                    if gen[0] == "p" or qk not in gen[1].free_symbols:
                        continue
                    if gen[0] != "v" or gen[1] != qk:
                        return None
                    partner, coef = None, e
                new = dict(factors)
                if e == 1:
                    del new[f]
                else:
                    new[f] = e - 1
                if partner is not None:
                    new[partner] = new.get(partner, 0) + 1
                nk = frozenset(new.items())
                out[nk] = out.get(nk, 0) + coef * c
        return alg.to_expr({key: c for key, c in out.items() if c != 0})

    def grouped_derivative(self, k: int, qk):
        """``d/dq_k`` of the grouped print (:attr:`grouped`): each monomial differentiated as
        :meth:`derivative` does, times its q-free coefficient (a named constant). ``None`` when the form
        was not grouped or a factor is another function of ``q_k``."""
        if self.grouped is None:
            return None
        out = []
        for coeff, key in self.grouped:
            if coeff == 0:
                continue
            d = Form(sp.Integer(1), {key: 1}, self.algebra).derivative(k, qk)
            if d is None:
                return None
            if d != 0:
                out.append(coeff * d)
        return sp.Add(*out)

    def split(self):
        """``[(q-monomial, coefficient)]`` (see :meth:`TrigAlgebra.split`); one item for an
        unexpanded form."""
        return [(mono, c) for _, mono, c in self.split_keyed()]

    def split_keyed(self):
        """:meth:`split` with each monomial's sparse key (``None`` for an unexpanded form)."""
        if self.terms is None:
            return [(None, sp.Integer(1), self.value)]
        return self.algebra.split_keyed(self.terms)


def parallel_runs(robot, samples: int = 3, tol: float = 1e-9):
    """Runs ``[i, i+1, ...]`` (0-based) of consecutive revolute joints with parallel axes pointing the
    same way at every configuration (the Puma's joints 2 and 3, the UR5's 2, 3 and 4): their angles
    add up. Found from the axes (angular rows of the base Jacobian) at seeded random configurations."""
    from ..model import JointType
    n = robot.n
    coords = robot.coordinates
    revolute = [j.type is JointType.REVOLUTE for j in coords]
    if n < 2 or sum(revolute) < 2:
        return []
    # the axes from the numeric (CasADi) Jacobian: the symbolic one of a URDF chain with general
    # origins took longer than the whole derivation should
    import numpy as np
    fs = [robot.numeric("jacobian", frame="base", link=t if len(robot.tips) > 1 else None) for t in robot.tips]
    # joint i + 1 must hang from joint i (always so on a chain; on a tree only along one branch)
    linked = [coords[i + 1].parent >= 0 and robot.joints[coords[i + 1].parent] is coords[i] for i in range(n - 1)]
    rng = random.Random(0)
    nfree = len(robot.free_parameters)
    parallel = [revolute[i] and revolute[i + 1] and linked[i] for i in range(n - 1)]
    for _ in range(samples):
        q = [rng.uniform(-2.0, 2.0) for _ in range(n)]
        args = [np.array(q)] + ([np.array([rng.uniform(0.5, 1.5) for _ in range(nfree)])] if nfree else [])
        Js = [np.asarray(f(*args), dtype=float) for f in fs]
        # a tree: each joint's column from a tool frame it moves (the others' are exact zeros)
        W = np.column_stack([next((Jt[3:6, k] for Jt in Js if np.any(Jt[:, k] != 0)), Js[0][3:6, k])
                             for k in range(n)])
        for i in range(n - 1):
            if not parallel[i]:
                continue
            a = [float(x) for x in W[:, i]]
            b = [float(x) for x in W[:, i + 1]]
            cross = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
            dot = sum(x * y for x, y in zip(a, b))
            if max(abs(c) for c in cross) > tol or dot <= 0:
                parallel[i] = False
    runs, run = [], []
    for i in range(n - 1):
        if parallel[i]:
            run = run or [i]
            run.append(i + 1)
        elif run:
            runs.append(run)
            run = []
    if run:
        runs.append(run)
    return runs


def absolute_angles(n: int, runs):
    """The angle basis with each run's cumulative sums: ``[(0,), (1,), (1, 2), (3,), ...]``."""
    basis = [(i,) for i in range(n)]
    for run in runs:
        for k, i in enumerate(run):
            basis[i] = tuple(run[:k + 1])
    return basis


class Simplifier:
    """The pipeline (module doc) for the expressions of one robot.

    ``values``: parameter values, for the magnitudes of terms (the spec's; with ``numeric`` there are
    no parameters left). More values (named constants) can be added with :meth:`add_values`.
    """

    def __init__(self, robot, numeric: bool = False, max_terms: int = DEFAULT_TERMS):
        self.robot = robot
        self.max_terms = max_terms
        values = {} if numeric else {s: v for s, v in robot.parameters.items() if v is not None}
        rates = list(robot.qd) + list(robot.qdd)
        self.algebras = [TrigAlgebra(robot.q, rates, values, None, max_terms)]
        runs = parallel_runs(robot)
        if runs:
            self.algebras.append(TrigAlgebra(robot.q, rates, values, absolute_angles(robot.n, runs), max_terms))
        self.runs = runs

    def add_values(self, values: dict):
        for alg in self.algebras:
            alg.values.update(values)

    def simplify(self, expr) -> Form:
        expr = as_expr(expr)
        if not expr.free_symbols:
            return Form(clean(expr))
        candidates = []
        for alg in self.algebras:
            try:
                terms = alg.expand(expr)
                scale = alg.scale(terms)
                reduced = alg.chop(alg.canonical(terms), scale, REL_ROUNDOFF)
                if not reduced:
                    return Form(sp.Integer(0), {}, alg)
                merged = alg.chop_sparse(alg.collapse(alg.chop(terms, scale, REL_ROUNDOFF)), scale, REL_ROUNDOFF)
                candidates.append((size(merged), alg, merged))
            except TooLarge:
                continue
        if not candidates:
            return Form(clean(expr), complete=False,
                        note=f"too large to expand within the budget of {self.max_terms} terms")
        _, alg, merged = min(candidates, key=lambda c: c[0])
        return Form.of_terms(merged, alg)

    def simplify_matrix(self, M):
        """``(list of Forms, row-major)`` of a matrix."""
        M = sp.Matrix(M)
        return [[self.simplify(M[i, j]) for j in range(M.cols)] for i in range(M.rows)]
