"""Exact coefficients of the base parameters where the geometry is symbolic.

Each dependent column's relation ``col(d) = sum_c gamma_c col(c)`` is found exactly in two ways:

* **local** (Khalil's grouping, found rather than tabulated): the Newton-Euler forces of body ``j``'s
  unit parameters, carried to its parent ``p``, and of ``p``'s own, at *free* parent velocities and
  accelerations (random rationals) -- six force rows and the torque of joint ``j`` per sample, whose
  entries hold only joint ``j``'s constants. A relation found there holds for every state; its
  columns may be dependent themselves, so the relations are composed in priority order into the
  base columns (``M_j`` into ``MX_{j-1}``, ``XX_{j-1}``, ... and on down the chain);
* **global**, where no local relation exists (the links near the base, whose parents cannot move
  freely, and the drive columns): the joint-frame regressor at random states whose ``cos q`` and
  ``sin q`` are rational (``t`` rational, ``q = 2 atan t``: ``cos q = (1 - t^2)/(1 + t^2)``,
  ``sin q = 2t/(1 + t^2)``) and whose rates are rational.

Both evaluate the recursion of :mod:`symkin.identification.regressor` in the ring ``QQ[parameters]``
(polynomial arithmetic on NumPy object arrays: no expression swell, no trigonometry) and solve
the column's small square system over it fraction-free (SymPy's ``DomainMatrix``); a solution is
kept when it is a polynomial in the parameters and agrees with the numerical ``beta`` at the robot's
values. Otherwise the column keeps its numerical coefficients.
"""
from __future__ import annotations

import dataclasses
import math
import random

import numpy as np
import sympy as sp
from sympy.polys.matrices import DomainMatrix
from sympy.polys.rings import ring

from ..dynamics import recursive as rb
from ..engines.numpy import NumpyEngine
from ..model import JointType
from .linalg import pivoted
from .parameters import layout, priority
from .regressor import joint_frame_function, regressor_rows, stacked


class _P:
    """A ring element that lets NumPy handle ``scalar * array`` (SymPy's ``PolyElement`` refuses arrays)."""
    __slots__ = ("p",)

    def __init__(self, p):
        self.p = p

    @staticmethod
    def _v(o):
        return o.p if isinstance(o, _P) else o

    def __add__(self, o):
        return NotImplemented if isinstance(o, np.ndarray) else _P(self.p + self._v(o))

    __radd__ = __add__

    def __sub__(self, o):
        return NotImplemented if isinstance(o, np.ndarray) else _P(self.p - self._v(o))

    def __rsub__(self, o):
        return _P(self._v(o) - self.p)

    def __mul__(self, o):
        return NotImplemented if isinstance(o, np.ndarray) else _P(self.p * self._v(o))

    __rmul__ = __mul__

    def __neg__(self):
        return _P(-self.p)

    def __eq__(self, o):
        return self.p == self._v(o)

    def __hash__(self):
        return hash(self.p)


class _RingEngine(NumpyEngine):
    """NumPy object arrays of ``QQ[parameters]`` elements; ``cos``/``sin`` of the placeholder angles
    are the sample's rationals."""
    name = "ring"

    def __init__(self, R, table):
        self.R = R
        self.table = table
        self.half = _P(R(sp.Rational(1, 2)))

    def matrix(self, rows):
        rows = [[x if isinstance(x, _P) else _P(self.R(x)) for x in r] for r in rows]
        return np.array(rows, dtype=object).reshape(len(rows), -1)

    def zeros(self, r, c=1):
        return self.matrix([[0] * c for _ in range(r)])

    def eye(self, n):
        return self.matrix([[int(i == k) for k in range(n)] for i in range(n)])

    def cos(self, x):
        return self.table[x][0]

    def sin(self, x):
        return self.table[x][1]

    def cross(self, a, b):
        a, b = a[:, 0], b[:, 0]
        return self.matrix([[a[1] * b[2] - a[2] * b[1]], [a[2] * b[0] - a[0] * b[2]], [a[0] * b[1] - a[1] * b[0]]])

    def dot(self, a, b):
        return sum((x * y for x, y in zip(a[:, 0], b[:, 0])), _P(self.R.zero))

    def _ring(self, x):
        return self.R(x.p if isinstance(x, _P) else x)

    def sign(self, x):
        return _P(self.R(int(np.sign(float(self.R.domain.to_sympy(self._ring(x).LC))))))

    def value(self, x):
        x = self._ring(x)
        return float(self.R.domain.to_sympy(x.LC)) if x.is_ground else None

    def is_zero(self, x):
        return self._ring(x) == 0

    def clean(self, m):
        return m


def _rational(x):
    """Floats as the exact rationals of their decimal form (``0.425 -> 17/40``, ``9.81 -> 981/100``)."""
    floats = x.atoms(sp.Float)
    return x.xreplace({f: sp.Rational(str(f)) for f in floats}) if floats else x


class Sampler:
    """Exact regressor rows of random rational states (``rows``) and, at the same states, the
    numerical rows at the robot's values (``numeric``); ``None`` from :func:`sampler` when the
    robot's constants are not polynomials in its parameters, or it has mimic or screw joints."""

    def __init__(self, robot, numeric, tree, R, params):
        self.robot, self.numeric, self.tree, self.R = robot, numeric, tree, R
        self.params = params
        self.rnd = random.Random(1)
        self.rows, self.numeric_rows = [], []

    def _rate(self):
        return sp.Rational(self.rnd.choice([-1, 1]) * self.rnd.randint(1, 9), self.rnd.randint(1, 9))

    def add(self, k=1):
        R = self.R
        for _ in range(k):
            table, q, qf = {}, [], []
            for i, j in enumerate(self.robot.coordinates):
                if j.type is JointType.PRISMATIC:
                    x = sp.Rational(self.rnd.randint(-9, 9), self.rnd.randint(1, 9))
                    q.append(_P(R(x)))
                    qf.append(float(x))
                else:
                    t = self._rate()
                    table[i] = (_P(R((1 - t ** 2) / (1 + t ** 2))), _P(R(2 * t / (1 + t ** 2))))
                    q.append(i)
                    qf.append(2 * math.atan(float(t)))
            qd = [self._rate() for _ in q]
            qdd = [self._rate() for _ in q]
            tree = dataclasses.replace(self.tree, E=_RingEngine(R, table))
            rows = regressor_rows(tree, q, [_P(R(x)) for x in qd], [_P(R(x)) for x in qdd], frame="joint")
            self.rows += [[R(_P._v(x)) for x in r] for r in rows]
            W = stacked(self.robot, [qf], [[float(x) for x in qd]], [[float(x) for x in qdd]],
                        quantity=joint_frame_function(self.robot), params=self.params)
            self.numeric_rows += list(W)


def sampler(robot, numeric, params):
    """A :class:`Sampler`, or ``None`` (see there)."""
    if any(j.mimic is not None or j.type is JointType.SCREW for j in robot.joints):
        return None
    tree = rb.compile_tree(robot.chain(numeric))
    consts = [tree.gravity] + [m for b in tree.bodies for m in (b.KR, b.Kp, b.v, b.w)]
    consts = [_rational(sp.Matrix(m)) for m in consts]
    gens = sorted(set().union(*(m.free_symbols for m in consts)), key=str)
    R, *_ = ring(gens, sp.QQ) if gens else ring([sp.Dummy("one")], sp.QQ)
    try:
        conv = [np.array([[_P(R(sp.expand(e))) for e in row] for row in m.tolist()], dtype=object) for m in consts]
    except (sp.polys.polyerrors.PolynomialError, sp.polys.polyerrors.CoercionFailed, ValueError, TypeError):
        return None                # not a polynomial in the parameters (sin(alpha), 1/a, sqrt, ...)
    it = iter(conv[1:])
    bodies = [dataclasses.replace(b, KR=next(it), Kp=next(it), v=next(it), w=next(it)) for b in tree.bodies]
    tree = dataclasses.replace(tree, bodies=bodies, gravity=conv[0])
    return Sampler(robot, numeric, tree, R, params)


def solve(A, b, R):
    """``A x = b`` over the fraction field of ``R`` (lists of ring elements); ``None`` if singular."""
    K = R.to_domain()
    M = DomainMatrix([list(r) + list(rb) for r, rb in zip(A, b)], (len(A), len(A[0]) + len(b[0])), K)
    k = len(A[0])
    try:                           # fraction-free (Bareiss): x = num / den over the polynomial ring
        num, den = M[:, :k].solve_den(M[:, k:])
    except (ZeroDivisionError, ValueError, sp.polys.matrices.exceptions.DMError):
        return None                # singular (a badly chosen set of rows)
    den = K.to_sympy(den)
    return [sp.factor_terms(sp.cancel(e / den)) for e in num.to_Matrix()]


def decimal(x):
    """Rationals with long denominators back to floats, for printing (``0.180625 m_2``, ``a_1/2``)."""
    reps = {r: sp.Float(float(r), 15) for r in x.atoms(sp.Rational) if r.q > 12}
    return x.xreplace(reps) if reps else x


def exact_beta(robot, numeric, st):
    """``beta`` of the structure ``st`` (nested lists: one row per base column, one column per
    dependent one) with exact entries where they could be found, else the numerical ones (SymPy
    floats); ``None`` when the robot's constants are not polynomials in its parameters."""
    if not st.dependent:
        return []
    S = sampler(robot, numeric, st.params)
    if S is None:
        return None
    subs = dict(zip(robot.free_parameters, st.params))
    if not numeric:
        subs.update(robot.parameter_values)
    ind = {c: r for r, c in enumerate(st.independent)}
    zero = set(st.no_effect)
    found = {}                       # dependent column -> {base column: coefficient}
    local = _Local(S)
    for d in st.dependent:
        k = st.dependent.index(d)
        want = {st.independent[r]: st.beta[r, k] for r in range(len(st.independent)) if st.beta[r, k] != 0}
        rel = local.relation(d)
        got = _compose(rel, ind, found, zero) if rel is not None else None
        if got is None or not _agrees(got, want, subs):
            got = _global_relation(S, st, k)
            if got is None or not _agrees(got, want, subs):
                got = {c: _float(v) for c, v in want.items()}
        found[d] = got
    beta = [[sp.Integer(0)] * len(st.dependent) for _ in st.independent]
    for k, d in enumerate(st.dependent):
        for c, v in found[d].items():
            beta[ind[c]][k] = decimal(v)
    return beta


def _float(x):
    return sp.Float(x, 15)


def _compose(rel, ind, found, zero):
    """A relation over any earlier columns -> over the base columns (``None`` if one is unknown)."""
    out = {}
    for c, g in rel.items():
        if c in zero:
            continue
        if c in ind:
            parts = {c: sp.Integer(1)}
        elif c in found:
            parts = found[c]
        else:
            return None
        for b, v in parts.items():
            out[b] = sp.expand(out.get(b, 0) + g * v)
    return {b: v for b, v in out.items() if v != 0}


def _agrees(got, want, subs, tol=1e-7):
    keys = set(got) | set(want)
    for c in keys:
        v = got.get(c, sp.Integer(0))
        num = float(v.xreplace(subs)) if v.free_symbols else float(v)
        w = want.get(c, 0.0)
        if abs(num - w) > tol * max(1.0, abs(w)):
            return False
    return True


def _polynomial(x, R):
    """The solution entries as SymPy expressions when every one is a polynomial, else ``None``."""
    if x is None:
        return None
    out = []
    for e in x:
        _, den = sp.fraction(sp.cancel(e))
        if den.free_symbols:
            return None
        out.append(sp.expand(e))
    return out


def _independent_rows(A, k):
    """``k`` row indices of ``A`` (floats) whose square subsystem is well conditioned, or ``None``."""
    if A.shape[0] < k:
        return None
    piv = pivoted(A.T, k)
    dg = np.abs(np.diag(np.linalg.qr(A[piv].T, mode="r")))
    if dg.min() <= 1e-9 * max(dg.max(), 1e-300):
        return None
    return sorted(piv)


def _global_relation(S, st, k):
    """Column ``st.dependent[k]`` over its numerical support, from whole-robot samples."""
    d = st.dependent[k]
    sup = [st.independent[r] for r in range(len(st.independent)) if st.beta[r, k] != 0]
    if not S.rows:
        S.add(-(-len(sup) // S.robot.n) + 1)
    for _attempt in range(4):
        pick = _independent_rows(np.array(S.numeric_rows)[:, sup], len(sup))
        if pick is not None:
            break
        S.add(2)
    else:
        return None
    x = _polynomial(solve([[S.rows[i][c] for c in sup] for i in pick], [[S.rows[i][d]] for i in pick], S.R), S.R)
    return None if x is None else dict(zip(sup, x))


class _Local:
    """Local relations of body ``j``'s columns with its own and its parent's (see the module docstring)."""

    def __init__(self, S):
        self.S = S
        self.R = S.R
        self.lay = layout(S.robot)
        self.rnd = random.Random(7)
        self.rows = {}               # body -> (exact rows, float rows, columns)
        self.values = {g: sp.Rational(self.rnd.randint(50, 150), 100) for g in self.R.gens}

    def relation(self, d):
        robot = self.S.robot
        body = next((i for i, cols in enumerate(self.lay.body) if d in cols), None)
        if body is None or robot.joints[body].parent < 0:
            return None
        p = robot.joints[body].parent
        if body not in self.rows:
            self.rows[body] = self._sample(body, p, 4)
        ex, fl, cols = self.rows[body]
        key = priority(robot, d)
        window = [c for c in cols if priority(robot, c) < key]
        A = fl[:, [cols.index(c) for c in window]]
        nrm = np.linalg.norm(A, axis=0)
        live = [k for k in range(len(window)) if nrm[k] > 1e-12 * max(nrm.max(), 1e-300)]
        if not live:
            return None
        An = A[:, live] / nrm[live]
        dg = np.abs(np.diag(np.linalg.qr(An, mode="r")))
        basis = [window[live[k]] for k in range(len(live)) if dg[k] > 1e-7]
        B = fl[:, [cols.index(c) for c in basis]]
        y = fl[:, cols.index(d)]
        g, *_ = np.linalg.lstsq(B, y, rcond=None)
        if np.linalg.norm(B @ g - y) > 1e-9 * max(np.linalg.norm(y), 1e-300):
            return None              # no local relation (a link near the base, special geometry)
        sup = [basis[k] for k in range(len(basis)) if abs(g[k]) * np.linalg.norm(B[:, k]) > 1e-10 * np.linalg.norm(y)]
        if not sup:
            return {}
        pick = _independent_rows(fl[:, [cols.index(c) for c in sup]], len(sup))
        if pick is None:
            return None
        x = _polynomial(solve([[ex[i][cols.index(c)] for c in sup] for i in pick],
                              [[ex[i][cols.index(d)]] for i in pick], self.R), self.R)
        return None if x is None else dict(zip(sup, x))

    def _sample(self, j, p, count):
        """Exact and float rows (7 per sample) over the columns of bodies ``p`` and ``j``."""
        from ..dynamics.spatial import (
            add6,
            cross_motion,
            dot6,
            force_to_parent,
            motion_to_child,
            scale6,
        )
        from ..dynamics.tree import joint_transform
        from .regressor import _unit_inertias
        R, rnd = self.R, self.rnd
        cols = list(self.lay.body[p]) + list(self.lay.body[j])
        b = self.S.tree.bodies[j]
        exact = []

        def rat():
            return sp.Rational(rnd.choice([-1, 1]) * rnd.randint(1, 9), rnd.randint(1, 9))
        for _ in range(count):
            table = {}
            if b.kind is JointType.PRISMATIC:
                qj = _P(R(rat()))
            else:
                t = rat()
                table["q"] = (_P(R((1 - t ** 2) / (1 + t ** 2))), _P(R(2 * t / (1 + t ** 2))))
                qj = "q"
            E = _RingEngine(R, table)
            vp, ap = (tuple(E.matrix([[rat()] for _ in range(3)]) for _ in range(2)) for _ in range(2))
            qd, qdd = _P(R(rat())), _P(R(rat()))
            Rm, pm = joint_transform(E, b, qj)
            v = add6(motion_to_child(E, Rm, pm, vp), scale6(qd, b.S))
            a = add6(add6(motion_to_child(E, Rm, pm, ap), scale6(qdd, b.S)), cross_motion(E, v, scale6(qd, b.S)))
            units = _unit_inertias(E)
            block = [[None] * len(cols) for _ in range(7)]
            for k, u in enumerate(units):
                f = u.body_force(E, ap, vp)                      # the parent's own
                block[0][k] = _P(R.zero)
                for r in range(6):
                    block[1 + r][k] = (f[0] if r < 3 else f[1])[r % 3, 0]
                f = u.body_force(E, a, v)                        # body j's, at joint j and carried to p
                block[0][10 + k] = dot6(E, b.S, f)
                fp = force_to_parent(E, Rm, pm, f)
                for r in range(6):
                    block[1 + r][10 + k] = (fp[0] if r < 3 else fp[1])[r % 3, 0]
            exact += [[R(_P._v(x)) for x in row] for row in block]
        vals = [self.values[g] for g in R.gens]
        fl = np.array([[float(R.domain.to_sympy(e(*vals))) if not e.is_ground else
                        float(R.domain.to_sympy(e.LC)) if e else 0.0 for e in row] for row in exact])
        return exact, fl, cols
