"""The solution steps of every closed-form family (:mod:`.closed_form`), written once against a
backend (:mod:`.subproblems`: floats for the solver, SymPy for the derivation, C for the export): the
family's constants, the target reduced to the chain, and the subproblems in order."""

from __future__ import annotations

import math
import types


from .subproblems import (add, cross, dot, line_sphere, matmul, matvec, norm2, project,
                             rotate, rotation_matrix, scale, sp1, sp1_flagged, sp2, sp3, sp3_planar, sp4, sp4_first,
                             sp4_unit, sub, transpose, unit_discriminant, TINY, WRIST_TINY)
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
        K.u6 = _perpendicular(axes[5].w, sqrt)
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

    ``tb`` comes from ``|w_a x Rw w_c|`` (:func:`.subproblems.unit_discriminant`), so a wrist
    1e-9 rad from its singularity keeps both branches. At the singularity (``Rot_b w_c = +-w_a``:
    only ``ta +- tc`` is fixed) ``ta = 0`` is the representative and the note says so.
    """
    zc = matvec(Rw, c.w)
    if not (flip and B.wrist_flip):
        for ta, tb in sp2(B, a.w, b.w, c.w, zc, a, b, unit=True):
            yield ta, tb, B.angle(c, _wrist_last(B, a, b, c, Rw, u, ta, tb))
        return
    tb = sp4_first(B, a.w, b.w, c.w, dot(a.w, zc), b.name, disc=unit_discriminant(a.w, b.w, c.w, zc))
    if tb is None:
        return
    cb, sb = _cs(B, tb)
    wc = rotate(b.w, cb, sb, c.w)
    ta, singular = sp1_flagged(B, a.w, wc, zc, a.name, note=False, tiny=WRIST_TINY)
    _note_wrist(B, singular, dot(a.w, wc), a.name, f"the axes of {a.name} and {c.name} are aligned", a.name, c.name,
                f"{a.name} = 0 chosen")
    tc = _wrist_last(B, a, b, c, Rw, u, ta, tb)
    for s in B.signs(b.name):
        if not B.require(B.either(B.negate(singular), B.lt(0, s))):
            continue
        turn = (1 - s) * (math.pi / 2)                  # 0, or pi for the flipped branch
        yield B.angle(a, ta + turn), B.angle(b, s * tb), B.angle(c, tc + turn)


def _note_wrist(B, singular, aligned, free, why, terms, last, choice):
    """The note of a wrist singularity: ``free`` is arbitrary because of ``why``; ``aligned`` the
    cosine between the two aligned axes (+-1): only ``terms + last`` (or ``- last``) is fixed."""
    for sign, cond in (("+", B.lt(0, aligned)), ("-", B.lt(aligned, 0))):
        B.note(B.both(singular, cond),
               f"{free} is arbitrary (the wrist singularity: {why}; only {terms} {sign} {last} is fixed); {choice}")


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
        for t5 in sp4_unit(B, h, a[4].w, a[5].w, matvec(Ra, a[5].w), a[4].name):
            t5 = B.angle(a[4], t5)
            for t6, phi in _wrist_splits(B, K, Ra, y1, t5):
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


#: where the split must move for the elbow to reach, it moves until ``cos^2`` of the elbow's angle is
#: ``ELBOW_MARGIN`` (1.4e-6 rad inside its reach: two elbow solutions, 2.8e-6 rad apart)
ELBOW_MARGIN = 1 - 1e-12
#: a wrist this near its singularity (``|sin q5|^2``) may move the split of ``phi`` and ``q6`` so that
#: the elbow reaches: the orientation then changes by the move times ``|sin q5|``, which must stay
#: below :data:`MOVE_COST` rad (the rounding the split carries there: 1e-16 / |sin q5| rad)
NEAR_WRIST = 1e-14
MOVE_COST = 1e-15


def _signed_sum(names, signs):
    text = " ".join(f"{'-' if s < 0 else '+'} {n}" for n, s in zip(names, signs))
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


def _wrist_splits(B, K, Ra, y1, t5):
    """``(q6, phi)`` of a three-parallel-axes arm for one ``q5`` (``phi = q2 + q3 + q4`` with the
    axes' signs): a generator (one pair).

    Regular: ``Rot6 (Ra^T h) = Rot5^T h`` (SP1) gives ``q6``, then the orientation gives ``phi``.
    At the wrist singularity (``Rot5 w6 = +-h``: the last axis parallel to the other three) only
    ``phi +- q6`` is fixed, and the split moves the wrist point on a circle about axis 4's point:
    ``q6 = 0`` is the representative where the elbow (joints 2, 3) then reaches the wrist point;
    where it does not, the split nearest it with which the elbow reaches (``|e - Rot(h, phi) f|``
    just inside the elbow's reach, ``e`` the point seen from axis 2, ``f`` the wrist point from
    axis 4: SP4, the root nearer ``q6 = 0``), and ``q6`` from the orientation (SP1). Near the
    singularity (``|sin q5| < 1e-7``) ``q6`` and ``phi`` are each known only to ``1e-16 / |sin q5|``
    (their sum exactly): the same move keeps an elbow near its reach from being lost, where it
    changes the orientation by less than :data:`MOVE_COST`. The C selects between the paths; the
    move itself is computed only where it is used (``B.when``).
    """
    a, h = K.axes, K.h
    c5, s5 = _cs(B, t5)
    label = _signed_sum([x.name for x in a[1:4]], K.signs)
    p1, p2 = matvec(transpose(Ra), h), rotate(a[4].w, c5, -s5, h)
    t6r, singular = sp1_flagged(B, a[5].w, p1, p2, a[5].name, note=False, tiny=WRIST_TINY)
    near = B.lt(norm2(cross(a[5].w, p2)), NEAR_WRIST)
    if near is False:                        # a regular target (floats), or the textbook's steps
        t6 = B.angle(a[5], t6r)
        yield t6, B.define("phi", _phi(B, K, Ra, t6, c5, s5, label), "the sum of the parallel joints' angles")
        return
    phi0 = _phi(B, K, Ra, t6r, c5, s5, label)      # with q6 = 0 where singular
    e = project(h, sub(y1, a[1].p))
    f = project(h, sub(K.center, a[3].p))
    l3, l2 = norm2(project(h, sub(a[3].p, a[2].p))), norm2(project(h, sub(a[1].p, a[2].p)))
    cp0, sp0 = _cs(B, phi0)
    d0 = (l2 + l3 - norm2(sub(e, rotate(h, cp0, sp0, f)))) / 2   # the elbow's SP3: d0^2 <= l2 l3 where it reaches
    keep = B.lt(d0 * d0, l2 * l3)
    use = B.both(near, B.negate(keep))
    aligned = dot(h, rotate(a[4].w, c5, s5, a[5].w))
    why = f"the axis of {a[5].name} is parallel to those of {a[1].name}, {a[2].name}, {a[3].name}"
    _note_wrist(B, B.both(singular, keep), aligned, a[5].name, why, label, a[5].name, f"{a[5].name} = 0 chosen")
    _note_wrist(B, B.both(singular, use), aligned, a[5].name, why, label, a[5].name,
                f"{a[5].name} = 0 would put the wrist point out of the elbow's reach: the {a[5].name} nearest 0 "
                f"with which the elbow reaches chosen")
    B.note(B.both(B.negate(singular), use),
           f"near the wrist singularity {a[5].name} and {label} are ill-conditioned (their sum is not): "
           f"the split nearest the computed one with which the elbow reaches chosen")
    # e . Rot(h, phi) f = dd: the elbow just inside its reach on the side d0 left it, clamped to the
    # circle; computed only where it is used (the C: inside an if)
    def moved():
        edge = B.sqrt(ELBOW_MARGIN * (l2 * l3))
        rho2 = l2 + l3 - 2 * B.select(B.lt(d0, 0), -edge, edge)
        A, Bc = dot(e, f), dot(e, cross(h, f))
        r2 = A * A + Bc * Bc
        r = B.sqrt(r2)
        dd = (norm2(e) + norm2(f) - rho2) / 2
        C = B.select(B.lt(dd, -r), -r, B.select(B.lt(r, dd), r, dd))
        root = B.sqrt(B.fmax(r2 - C * C, 0))
        base, half = B.atan2(Bc, A), B.atan2(root, C)
        flat = B.lt(r2, TINY * K.L2 * K.L2)
        plus = B.trig_angle(A, Bc, C, base, half, 1, root, flat)
        minus = B.trig_angle(A, Bc, C, base, half, -1, -root, flat)
        cpp, spp = _cs(B, plus)
        cpm, spm = _cs(B, minus)
        nearer = B.lt(cpm * cp0 + spm * sp0, cpp * cp0 + spp * sp0)       # the root nearer phi0
        phi_s, cps, sps = B.select(nearer, plus, minus), B.select(nearer, cpp, cpm), B.select(nearer, spp, spm)
        # Rot6 = Rot5^T Rot(h, -phi) Ra: q6 from a unit vector normal to w6 (SP1)
        v6 = rotate(a[4].w, c5, -s5, rotate(h, cps, -sps, matvec(Ra, K.u6)))
        t6s = sp1_flagged(B, a[5].w, K.u6, v6, a[5].name, note=False)[0]
        chord2 = (cps - cp0) * (cps - cp0) + (sps - sp0) * (sps - sp0)         # |2 sin(move / 2)|^2
        return phi_s, cps, sps, t6s, chord2
    phi, cp, sphi, t6, chord2 = B.when(use, moved, (phi0, cp0, sp0, t6r, 0.0))
    # off the singularity the move must cost less than MOVE_COST: |2 sin(move / 2)| |sin q5| small
    if not B.require(B.either(B.negate(use), B.either(singular,
                                                      B.lt(chord2 * norm2(cross(a[5].w, p2)), MOVE_COST ** 2)))):
        return
    B.remember(phi, cp, sphi)
    yield B.angle(a[5], t6), B.define("phi", phi, "the sum of the parallel joints' angles")


def _phi(B, K, Ra, t6, c5, s5, label):
    """``phi``, the rotation about the parallel axes: ``Rot(h, phi) = Ra Rot6^T Rot5^T`` (SP1 on ``u``)."""
    a = K.axes
    c6, s6 = _cs(B, t6)
    v = matvec(Ra, rotate(a[5].w, c6, -s6, rotate(a[4].w, c5, -s5, K.u)))
    return sp1(B, K.h, K.u, v, label)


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
