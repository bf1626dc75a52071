"""The solution steps of every closed-form family (:mod:`.closed_form`), written once against a
backend (:mod:`.subproblems`: floats for the solver, SymPy for the derivation, C for the export): the
family's constants, the target reduced to the chain, and the subproblems in order."""

from __future__ import annotations

import math
import types


from .subproblems import (add, cross, dot, line_sphere, matmul, matvec, norm2, project,
                             rotate, rotation_matrix, scale, sp1, sp1_flagged, sp2, sp3, sp3_planar, sp4, sp4_first,
                             sub, transpose)
from .geometry import (ANGLE_TOL, IDENTITY, _norm,
                       meet_point)



def _unit(v, sqrt):
    n = sqrt(norm2(v))
    return scale(1 / n, v)


def _perpendicular(h, sqrt):
    """A unit vector normal to ``h``: the basis vector most normal to ``h``, made normal to it."""
    k = min(range(3), key=lambda i: abs(float(h[i])))
    e = tuple(1 if i == k else 0 for i in range(3))
    return _unit(project(h, e), sqrt)


def constants(plan, axes, p_M, L, sqrt=math.sqrt):
    """The constants of ``plan`` for the (reduced, not yet inverted) chain ``axes``: any scalar type.

    ``sqrt``: ``math.sqrt`` for floats, ``sympy.sqrt`` for the derivation.
    """
    if plan.inverted:
        axes = [a.reversed() for a in reversed(axes)]
    K = types.SimpleNamespace(axes=axes, L2=L * L, x0=p_M, rule=plan.rule)
    if plan.family == "spherical wrist":
        K.center = meet_point(axes[3], axes[4])
        K.u = _unit(cross(axes[4].w, axes[5].w), sqrt)
        w3, w4, w5 = (tuple(float(x) for x in ax.w) for ax in axes[3:6])
        K.flip = abs(dot(w3, w4)) < ANGLE_TOL and abs(dot(w5, w4)) < ANGLE_TOL and _norm(cross(w3, w5)) < ANGLE_TOL
        K.o = _rule_point(plan.rule, axes[0], axes[1], axes[2])
    elif plan.family == "three parallel axes":
        K.h = axes[1].w
        K.signs = tuple(1 if float(dot(axes[i].w, K.h)) > 0 else -1 for i in (1, 2, 3))
        K.center = meet_point(axes[4], axes[5])
        K.u = _perpendicular(K.h, sqrt)
    elif plan.family == "planar":
        rev = [a for a in axes if not a.prismatic]
        K.revolute = rev
        K.prismatic = next((a for a in axes if a.prismatic), None)
        K.h = rev[0].w
        K.signs = tuple(1 if float(dot(a.w, K.h)) > 0 else -1 for a in rev)
        K.u = _perpendicular(K.h, sqrt)
    elif plan.family == "positioning arm":
        K.o = _rule_point(plan.rule, axes[0], axes[1], axes[2])
    return K


def _rule_point(rule, a, b, c):
    if rule == "ab_meet":
        return meet_point(a, b)
    if rule == "bc_meet":
        return meet_point(b, c)
    return None


def target_pose(B, K, plan, R_g, p_g):
    """``g`` (or ``g^-1`` for an inverted plan) as the plan reads it."""
    if not plan.inverted:
        return R_g, p_g
    Rt = transpose(R_g)
    return Rt, scale(-1, matvec(Rt, p_g))


def run(B, plan, K, R_g, p_g):
    """Write the solution steps of ``plan`` for ``g = T M^-1 = (R_g, p_g)`` with backend ``B``."""
    R, p = target_pose(B, K, plan, R_g, p_g)
    if plan.inverted:
        R = B.define("R_v", R, "the rotation of g⁻¹ (the chain is solved inverted)")
        p = B.define("p_v", p, "the position of g⁻¹")
    {"spherical wrist": _spherical_wrist, "three parallel axes": _three_parallel,
     "planar": _planar, "positioning arm": _positioning}[plan.family](B, K, R, p)


# -- the steps ------------------------------------------------------------------


def _cs(B, t):
    return B.cos(t), B.sin(t)


def _apply(B, ax, t, x):
    """``E_ax(t) x``."""
    if ax.prismatic:
        return add(x, scale(t, ax.w))
    c, s = _cs(B, t)
    return add(ax.p, rotate(ax.w, c, s, sub(x, ax.p)))


def _undo(B, ax, t, y):
    """``E_ax(t)^-1 y``."""
    if ax.prismatic:
        return sub(y, scale(t, ax.w))
    c, s = _cs(B, t)
    return add(ax.p, rotate(ax.w, c, -s, sub(y, ax.p)))


def _rotation(B, ax, t):
    if ax.prismatic:
        return IDENTITY
    c, s = _cs(B, t)
    return rotation_matrix(ax.w, c, s)


def position3(B, K, a, b, c, x, y):
    """Every ``(ta, tb, tc)`` with ``E_a(ta) E_b(tb) E_c(tc) x = y``, by ``K.rule`` (a generator)."""
    L2 = K.L2
    if K.rule == "bc_parallel":            # h . (E_a^-1 y) = h . x (SP4), then the planar b, c
        h = b.w
        if a.prismatic:
            first = [dot(h, sub(y, x)) / dot(h, a.w)]
        else:
            first = sp4(B, sub(y, a.p), a.w, h, dot(h, sub(x, a.p)), a.name, L2)
        for ta in first:
            ta = B.angle(a, ta)
            y1 = B.define("y1", _undo(B, a, ta, y), f"the target point with {a.name} undone")
            for tc in sp3_planar(B, c.w, sub(x, c.p), sub(b.p, c.p), norm2(project(h, sub(y1, b.p))), c.name, L2):
                tc = B.angle(c, tc)
                xc = _apply(B, c, tc, x)
                tb = B.angle(b, sp1(B, b.w, sub(xc, b.p), sub(y1, b.p), b.name, L2))
                yield ta, tb, tc
    elif K.rule == "ab_parallel":          # h . (E_c x) = h . y (SP4), then the planar a, b
        h = a.w
        if c.prismatic:
            first = [dot(h, sub(y, x)) / dot(h, c.w)]
        else:
            first = sp4(B, h, c.w, sub(x, c.p), dot(h, sub(y, c.p)), c.name, L2)
        for tc in first:
            tc = B.angle(c, tc)
            xc = _apply(B, c, tc, x)
            for tb in sp3_planar(B, b.w, sub(xc, b.p), sub(a.p, b.p), norm2(project(h, sub(y, a.p))), b.name, L2):
                tb = B.angle(b, tb)
                xb = _apply(B, b, tb, xc)
                ta = B.angle(a, sp1(B, a.w, sub(xb, a.p), sub(y, a.p), a.name, L2))
                yield ta, tb, tc
    elif K.rule == "ab_meet":              # |E_c x - o| = |y - o| (SP3), then SP2 for a, b
        o = K.o
        d2 = norm2(sub(y, o))
        if c.prismatic:
            first = line_sphere(B, c.w, x, o, d2, c.name, L2)
        else:
            first = sp3(B, c.w, sub(x, c.p), sub(o, c.p), d2, c.name, L2)
        for tc in first:
            tc = B.angle(c, tc)
            xc = _apply(B, c, tc, x)
            for ta, tb in sp2(B, a.w, b.w, sub(xc, o), sub(y, o), a, b, L2):
                yield ta, tb, tc
    elif K.rule == "bc_meet":              # |E_a^-1 y - o| = |x - o| (SP3), then SP2 for b, c
        o = K.o
        d2 = norm2(sub(x, o))
        if a.prismatic:
            first = line_sphere(B, scale(-1, a.w), y, o, d2, a.name, L2)
        else:
            first = sp3(B, a.w, sub(o, a.p), sub(y, a.p), d2, a.name, L2)
        for ta in first:
            ta = B.angle(a, ta)
            y1 = B.define("y1", _undo(B, a, ta, y), f"the target point with {a.name} undone")
            for tb, tc in sp2(B, b.w, c.w, sub(x, o), sub(y1, o), b, c, L2):
                yield ta, tb, tc
    else:   # pragma: no cover - detect() only makes the rules above
        raise ValueError(f"unknown positioning rule {K.rule!r}")


def orientation3(B, a, b, c, Rw, u, flip=False):
    """Every ``(ta, tb, tc)`` with ``Rot_a(ta) Rot_b(tb) Rot_c(tc) = Rw`` (three revolute axes
    through one point): SP2 on ``w_c``, then SP1 on ``u`` (a unit vector normal to ``w_c``).

    ``flip`` (``w_a``, ``w_c`` normal to ``w_b`` and parallel to each other, as in a PUMA's
    wrist): one branch is solved and the other is its wrist flip
    ``Rot_a(ta + pi) Rot_b(-tb) Rot_c(tc + pi)``, which is the same rotation (half the ``atan2``);
    at the wrist singularity the flip lies on the same continuum and is dropped.
    """
    zc = matvec(Rw, c.w)
    if not (flip and B.wrist_flip):
        for ta, tb in sp2(B, a.w, b.w, c.w, zc, a, b):
            yield ta, tb, B.angle(c, _wrist_last(B, a, b, c, Rw, u, ta, tb))
        return
    tb = sp4_first(B, a.w, b.w, c.w, dot(a.w, zc), b.name)
    if tb is None:
        return
    cb, sb = _cs(B, tb)
    ta, singular = sp1_flagged(B, a.w, rotate(b.w, cb, sb, c.w), zc, a.name)
    tc = _wrist_last(B, a, b, c, Rw, u, ta, tb)
    for s in B.signs(b.name):
        if not B.require(B.either(B.negate(singular), B.lt(0, s))):
            continue
        turn = (1 - s) * (math.pi / 2)                  # 0, or pi for the flipped branch
        yield B.angle(a, ta + turn), B.angle(b, s * tb), B.angle(c, tc + turn)


def _wrist_last(B, a, b, c, Rw, u, ta, tb):
    """``tc`` from ``Rot_c(tc) u = Rot_b(tb)^T Rot_a(ta)^T Rw u`` (SP1)."""
    ca, sa = _cs(B, ta)
    cb, sb = _cs(B, tb)
    v = rotate(b.w, cb, -sb, rotate(a.w, ca, -sa, matvec(Rw, u)))
    return sp1(B, c.w, u, v, c.name)


def _spherical_wrist(B, K, R, p):
    a = K.axes
    y = B.define("p_c", add(matvec(R, K.center), p), "the wrist centre (where the last three axes meet)")
    for t123 in position3(B, K, a[0], a[1], a[2], K.center, y):
        R123 = matmul(matmul(_rotation(B, a[0], t123[0]), _rotation(B, a[1], t123[1])), _rotation(B, a[2], t123[2]))
        Rw = B.define("R_w", matmul(transpose(R123), R), "the wrist's rotation Rot_4 Rot_5 Rot_6")
        for t456 in orientation3(B, a[3], a[4], a[5], Rw, K.u, K.flip):
            B.solution(list(zip(a, t123 + t456)))


def _three_parallel(B, K, R, p):
    a = K.axes
    h, (s2, s3, s4), c = K.h, K.signs, K.center
    L2 = K.L2
    y = B.define("p_c", add(matvec(R, c), p), f"where the axes of {a[4].name} and {a[5].name} meet")
    # h . (E1^-1 y) = h . c: the distance of y from the plane of the parallel axes
    for t1 in sp4(B, sub(y, a[0].p), a[0].w, h, dot(h, sub(c, a[0].p)), a[0].name, L2):
        t1 = B.angle(a[0], t1)
        c1, s1 = _cs(B, t1)
        Ra = matmul(rotation_matrix(a[0].w, c1, -s1), R)           # Rot_1^T R = Rot_234 Rot_5 Rot_6
        y1 = B.define("y1", _undo(B, a[0], t1, y), f"the point with {a[0].name} undone")
        # h . Rot5 w6 = h . Ra w6 (Rot_234 leaves h alone)
        for t5 in sp4(B, h, a[4].w, a[5].w, dot(h, matvec(Ra, a[5].w)), a[4].name):
            t5 = B.angle(a[4], t5)
            c5, s5 = _cs(B, t5)
            # Rot6 (Ra^T h) = Rot5^T h
            t6 = B.angle(a[5], sp1(B, a[5].w, matvec(transpose(Ra), h), rotate(a[4].w, c5, -s5, h), a[5].name))
            c6, s6 = _cs(B, t6)
            # Rot(h, phi) = Ra Rot6^T Rot5^T, phi = +-q2 +-q3 +-q4
            v = matvec(Ra, rotate(a[5].w, c6, -s6, rotate(a[4].w, c5, -s5, K.u)))
            phi = B.define("phi", sp1(B, h, K.u, v, f"{a[1].name} + {a[2].name} + {a[3].name}"),
                           "the sum of the parallel joints' angles")
            cp, sphi = _cs(B, phi)
            # E2 E3 (point of axis 4) = E1^-1 y - Rot(h, phi) (c - point of axis 4): a planar 2R
            y2 = B.define("y2", sub(y1, rotate(h, cp, sphi, sub(c, a[3].p))),
                          f"where the axis of {a[3].name} must be")
            for t3 in sp3_planar(B, a[2].w, sub(a[3].p, a[2].p), sub(a[1].p, a[2].p),
                                 norm2(project(h, sub(y2, a[1].p))), a[2].name, L2):
                t3 = B.angle(a[2], t3)
                x3 = _apply(B, a[2], t3, a[3].p)
                t2 = B.angle(a[1], sp1(B, a[1].w, sub(x3, a[1].p), sub(y2, a[1].p), a[1].name, L2))
                t4 = B.angle(a[3], s4 * (phi - s2 * t2 - s3 * t3))
                B.solution(list(zip(a, (t1, t2, t3, t4, t5, t6))))


def _planar(B, K, R, p):
    rev, pr, h = K.revolute, K.prismatic, K.h
    L2 = K.L2
    y = add(matvec(R, K.x0), p)
    solved = []
    if pr is not None:      # the height along h is the prismatic joint's alone
        t = B.angle(pr, dot(h, sub(y, K.x0)) / dot(h, pr.w))
        solved.append((pr, t))
        y = sub(y, scale(t, pr.w))
    x = K.x0
    if len(rev) == 3:       # the orientation phi = q1 + q2 + q3 places the third axis
        phi = B.define("phi", sp1(B, h, K.u, matvec(R, K.u), "the tool angle"), "the tool's angle about the axes")
        cp, sphi = _cs(B, phi)
        y = sub(y, rotate(h, cp, sphi, sub(x, rev[2].p)))
        x = rev[2].p
    r0, r1 = rev[0], rev[1]
    for t1 in sp3_planar(B, r1.w, sub(x, r1.p), sub(r0.p, r1.p), norm2(project(h, sub(y, r0.p))), r1.name, L2):
        t1 = B.angle(r1, t1)
        x1 = _apply(B, r1, t1, x)
        t0 = B.angle(r0, sp1(B, r0.w, sub(x1, r0.p), sub(y, r0.p), r0.name, L2))
        out = solved + [(r0, t0), (r1, t1)]
        if len(rev) == 3:
            s0, s1, s2 = K.signs
            out.append((rev[2], B.angle(rev[2], s2 * (phi - s0 * t0 - s1 * t1))))
        B.solution(sorted(out, key=lambda pair: pair[0].index))


def _positioning(B, K, R, p):
    a = K.axes
    y = B.define("p_t", add(matvec(R, K.x0), p), "the tool point")
    for t in position3(B, K, a[0], a[1], a[2], K.x0, y):
        B.solution(list(zip(a, t)))
