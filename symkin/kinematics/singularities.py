"""Singularities: the square task Jacobian, ``det J`` factored, its zeros named geometrically."""
from __future__ import annotations

import sympy as sp

from ..model import JointType


def task_rows(J):
    """Indices of the rows of a (SymPy) Jacobian that are not identically zero."""
    return [i for i in range(J.shape[0]) if any(sp.simplify(J[i, j]) != 0 for j in range(J.shape[1]))]


def reduced_jacobian(J, rows=None):
    """The square (or task) part of ``J`` used for det J and manipulability.

    ``rows`` picks rows explicitly; by default the rows that are not identically zero,
    and, when more remain than joints, the first ``n`` of them (linear rows first),
    which gives the textbook ``J_v`` of planar arms.
    """
    n = J.shape[1]
    if rows is None:
        rows = task_rows(J)
        if len(rows) > n:
            rows = rows[:n]
    return J.extract(list(rows), list(range(n))), list(rows)


def jacobian_determinant(J, rows=None):
    """``det`` of the square part of a SymPy Jacobian, factored (2R arm: ``a1 a2 sin(q2)``)."""
    Jr, _ = reduced_jacobian(J, rows)
    if Jr.shape[0] != Jr.shape[1]:
        raise ValueError(f"the Jacobian's task part is {Jr.shape[0]}x{Jr.shape[1]}, not square; pick rows")
    d = sp.trigsimp(sp.simplify(Jr.det(method="berkowitz")))
    return sp.factor(d)


def singular_configurations(det, q):
    """Solve ``det J = 0`` factor by factor: ``{factor: [{q_i: value}, ...]}``."""
    out = {}
    _, factors = sp.factor_list(det)
    qs = set(q)
    for f, _ in factors:
        if not (f.free_symbols & qs):
            continue
        sols = []
        for qi in [s for s in q if s in f.free_symbols]:
            ab = first_harmonic(f, qi) if len(f.free_symbols & qs) == 1 else None
            if ab is not None:      # A sin q + B cos q = 0: q = atan2(-B, A) and that + pi
                A, B = ab
                sols.extend([{qi: sp.atan2(-B, A)}, {qi: sp.atan2(B, -A)}])
                continue
            try:
                vals = sp.solve(f, qi)
            except NotImplementedError:
                vals = []
            sols.extend({qi: v} for v in vals)
        out[f] = sols
    return out


def first_harmonic(expr, q):
    """``(A, B)`` when ``expr`` is ``A sin(q) + B cos(q)`` with both nonzero, else ``None``."""
    s, c = sp.Dummy("s"), sp.Dummy("c")
    e = sp.expand(sp.expand_trig(expr)).xreplace({sp.sin(q): s, sp.cos(q): c})
    if e.has(q):
        return None
    try:
        poly = sp.Poly(e, s, c)
    except sp.PolynomialError:
        return None
    A, B = poly.coeff_monomial(s), poly.coeff_monomial(c)
    if poly.total_degree() != 1 or poly.coeff_monomial(1) != 0 or A == 0 or B == 0:
        return None
    return A, B


def singular_plane(robot, factor, samples: int = 6, seed: int = 0, tol: float = 1e-9):
    """Explain a singular factor ``f(q)`` geometrically, if it is one of the common kind:
    ``f = c * (e · (o_k - o_j))`` for a frame origin ``o_k``, the origin ``o_j`` and an axis ``e`` of
    an earlier frame, so ``f = 0`` exactly when ``o_k`` lies in that plane, and the plane holds at
    least two joint axes (the shoulder singularity of the Puma 560 and the UR5: the wrist point in
    the plane of the axes of joints 1 and 2).

    Checked numerically at seeded random configurations (parameters at their values). Returns
    ``(k, same_point_frames, joints)`` with 1-based frame and joint numbers, or ``None``.
    """
    import numpy as np
    f = factor.subs(robot.parameter_values)
    if robot.free_parameters or f.free_symbols - set(robot.q) or not f.free_symbols:
        return None                     # parameters without values: nothing to evaluate the frames with
    fn = sp.lambdify(list(robot.q), f, "numpy", dummify=True)   # joint names are not Python names
    frames, Js = robot.numeric("frames"), robot.numeric("jacobian", frame="space")
    base = np.asarray(robot.base.subs(robot.parameter_values), dtype=float)
    rng = np.random.default_rng(seed)
    n = robot.n
    data = []
    for _ in range(samples):
        q = rng.uniform(-2.0, 2.0, n)
        F = np.asarray(frames(q))
        Ts = [base] + np.hsplit(F, F.shape[1] // 4)[:n]          # frames 0..n
        J = np.asarray(Js(q))
        axes = []
        for i in range(n):
            if robot.joints[i].type is not JointType.REVOLUTE:
                axes.append(None)
                continue
            w, v = J[3:, i], J[:3, i]
            axes.append((w, np.cross(w, v)))                     # direction, a point on the axis
        data.append((float(fn(*q)), Ts, axes))
    if min(abs(d[0]) for d in data) < 1e-6:
        return None
    for j in range(n):
        for a in range(3):
            hits = []
            for k in range(j + 1, n + 1):
                vals = [float(Ts[j][:3, a] @ (Ts[k][:3, 3] - Ts[j][:3, 3])) / fv for fv, Ts, _ in data]
                if abs(vals[0]) > tol and max(vals) - min(vals) <= tol * max(1.0, abs(vals[0])):
                    hits.append(k)
            if not hits:
                continue
            joints = []
            for i in range(n):
                inside = all(ax[i] is not None
                             and abs(Ts[j][:3, a] @ ax[i][0]) < tol
                             and abs(Ts[j][:3, a] @ (ax[i][1] - Ts[j][:3, 3])) < tol * max(1.0, np.abs(ax[i][1]).max())
                             for _, Ts, ax in data)
                if inside:
                    joints.append(i + 1)
            if len(joints) < 2:
                continue
            last = hits[-1]
            same = [k for k in hits if all(np.allclose(Ts[k][:3, 3], Ts[last][:3, 3], atol=tol) for _, Ts, _ in data)]
            k = same[0]
            return k, [x for x in same if x != k], joints
    return None
