"""Closed-form inverse kinematics from the geometry of the joint axes: every solution.

``symkin.ik_all(robot, T)`` (:func:`ik_all`) returns all joint vectors with
``T_world_tool(q) = T`` for the arm families whose structure admits a closed form. The
family is read off the screw axes (``robot.screw_axes("space", numeric=True)``: a unit axis
``w_i`` and a point ``p_i`` per revolute joint, a direction per prismatic one), never
from the robot's name:

* **spherical wrist** (Pieper): the last three axes meet in a point ``c`` (PUMA 560, Kinova
  Jaco, Stanford arm). ``E4 E5 E6`` fix ``c``, so the first three joints place it:
  ``E1 E2 E3 c = g c`` (with ``g = T M^-1``), then ``Rot4 Rot5 Rot6 = (Rot1 Rot2 Rot3)^T R_g``
  (SP2, then SP1). The first three joints are solved by the first rule that applies:
  axes 2 and 3 parallel (SP4 for joint 1, then the planar elbow: SP3, SP1 -- the textbook
  PUMA), axes 1 and 2 parallel (SP4, SP3, SP1), axes 1 and 2 meet (SP3 or a quadratic for a
  prismatic joint 3, then SP2 -- the Stanford arm), axes 2 and 3 meet (SP3, SP2). Up to 8
  solutions.
* **three parallel axes** (UR3/5/10): axes 2, 3, 4 parallel (direction ``h``), axes 5 and 6
  meet in ``c``. ``h . (E1^-1 g c) = h . c`` gives joint 1 (SP4), ``h . Rot5 w6 = h . Rot1^T R_g w6``
  joint 5 (SP4), then joint 6 and ``phi = q2 + q3 + q4`` (SP1) and the planar 2R of joints 2, 3
  (SP3, SP1). Up to 8.
* the **mirrored** chains (the first three axes meet, or axes 3, 4, 5 parallel with 1, 2 meeting):
  the chain is inverted, ``g^-1 = E6^-1 ... E1^-1``, and solved as above.
* **planar** arms and the SCARA: every revolute axis parallel (``h``), at most one prismatic joint
  along ``h``; 2 or 3 revolute joints (planar 2R, 3R, SCARA RRPR). Up to 2.
* a **3-joint positioning arm** (a non-planar 3R/RRP): the tool point by the rules above. Up to 4.
* **7-DoF arms with one joint given** (``free={"q7": value}``): the given joint is folded into the
  chain and the remaining 6 joints solved as above (the Panda with ``q7`` given has a spherical
  shoulder, axes 1-3 meet: the mirrored case).

Every other arm raises :class:`NoClosedFormError` naming the axes that do not meet or are not
parallel, and pointing at the numeric ``symkin.ik(..., method="auto")``.

The solution steps are the subproblems of :mod:`symkin.inverse_kinematics.subproblems`, written once against a
backend: floats here, SymPy in :mod:`symkin.printing.ik_derivation` (the textbook derivation), C in
:mod:`symkin.codegen.ik_all` (``symkin export --functions ik_all``).

Each candidate is checked by the robot's forward kinematics and polished by up to
:data:`POLISH_STEPS` Newton steps (the geometry of a URDF is parallel/concurrent only to its
rounding); candidates that miss the target by more than ``tolerance`` are dropped. Revolute
angles are wrapped into ``(-pi, pi]``; where that value is outside the joint's limits but
``value +- 2 pi`` is inside, that one is reported. ``within_limits`` flags each solution
(``within_limits=True`` keeps only those). Duplicates (within :data:`DUPLICATE_TOL`) are merged.
Singular targets: where a subproblem has a continuum of solutions (the wrist singularity
``q5 = 0``, a point on a joint axis) the representative with that joint at 0 is returned and
its ``notes`` say so; where two branches meet (the elbow stretched) the single solution is
returned, noted as well.
"""
from __future__ import annotations

import math
import time
import types
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError
from .subproblems import (FloatBackend, add, cross, dot, line_sphere, matmul, matvec, norm2, project,
                             rotate, rotation_matrix, scale, sp1, sp1_flagged, sp2, sp3, sp3_planar, sp4, sp4_first,
                             sub, transpose)

#: two axes whose unit directions differ by less than this (|w_a x w_b|, rad) are parallel
ANGLE_TOL = 1e-5
#: two axes closer than this times the arm's size meet (and a point this close is on an axis)
LENGTH_TOL = 1e-5
#: Newton steps that polish each candidate against the robot's forward kinematics
POLISH_STEPS = 10
#: solutions closer than this (each joint, rad or m, revolute angles modulo 2 pi) are one
DUPLICATE_TOL = 1e-7
#: default acceptance: position error [m] and rotation error [rad] after polishing
DEFAULT_TOLERANCE = 1e-10

TWO_PI = 2 * math.pi
IDENTITY = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


class NoClosedFormError(SpecError):
    """The arm's geometry admits none of the closed forms (the message says which axes fail)."""


@dataclass(frozen=True)
class Axis:
    """A joint's axis at the home pose, in world coordinates.

    ``w``: unit direction (the rotation axis, or the translation of a prismatic joint);
    ``p``: a point on a revolute axis (the origin for a prismatic joint); ``index``: the
    joint's position in ``robot.coordinates``. Entries are floats, or SymPy for the derivation.
    """
    index: int
    name: str
    prismatic: bool
    w: tuple
    p: tuple

    def reversed(self) -> "Axis":
        """The same line turning (or sliding) the other way: ``E(-theta)``."""
        return Axis(self.index, self.name, self.prismatic, tuple(-x for x in self.w), self.p)

    def moved(self, R, t) -> "Axis":
        """The axis carried by the rigid motion ``x -> R x + t``."""
        p = self.p if self.prismatic else add(matvec(R, self.p), t)
        return Axis(self.index, self.name, self.prismatic, matvec(R, self.w), p)


# ----------------------------------------------------------------------------
# the chain's axes


def _snap(x: float) -> float:
    """Rounding noise of the home-pose FK (cos(pi/2) = 6e-17) becomes an exact 0."""
    x = float(x)
    return 0.0 if abs(x) < 1e-14 else x


def chain_axes(robot, symbolic=False):
    """``(axes, M)``: the joints' :class:`Axis` at q = 0 and the home pose ``M`` (3x3 rows, 3-tuple).

    ``symbolic``: SymPy entries over the robot's parameters (for the derivation), else floats.
    Returns ``(axes, (R_M, p_M))``.
    """
    import sympy as sp
    from ..model import JointType
    key = ("ik", "closed_form_axes", bool(symbolic))
    if key in robot.memo:
        return robot.memo[key]
    M, S = robot.screw_axes("space", numeric=not symbolic)
    conv = sp.simplify if symbolic else _snap
    axes = []
    for i, (j, s) in enumerate(zip(robot.coordinates, S)):
        if j.type is JointType.SCREW:
            raise NoClosedFormError(f"no closed-form IK for {robot.name}: joint {j.name!r} is a screw joint; "
                                    f"use method='auto' (numeric IK)")
        v = tuple(s[k, 0] for k in range(3))
        w = tuple(s[k, 0] for k in range(3, 6))
        if j.type is JointType.PRISMATIC:
            axes.append(Axis(i, j.name, True, tuple(conv(x) for x in v), (0.0, 0.0, 0.0) if not symbolic
                             else (sp.Integer(0),) * 3))
        else:
            p = cross(w, v)             # for a unit w and v = -w x q: the point of the axis nearest the origin
            axes.append(Axis(i, j.name, False, tuple(conv(x) for x in w), tuple(conv(x) for x in p)))
    R_M = tuple(tuple(conv(M[r, c]) for c in range(3)) for r in range(3))
    p_M = tuple(conv(M[r, 3]) for r in range(3))
    robot.memo[key] = (axes, (R_M, p_M))
    return robot.memo[key]


def arm_size(axes, p_M) -> float:
    """A length scale of the arm [m]: the farthest axis point or tool origin from the base (at least 0.1)."""
    pts = [a.p for a in axes if not a.prismatic] + [p_M]
    return max([0.1] + [math.sqrt(norm2(p)) for p in pts])


# ----------------------------------------------------------------------------
# geometry tests (floats)


def _norm(v):
    return math.sqrt(norm2(v))


def _angle(a, b):
    """|w_a x w_b|: 0 for parallel (or anti-parallel) axes."""
    return _norm(cross(a.w, b.w))


def _line_distance(a, b):
    """Distance between two (revolute) axes as lines."""
    n = cross(a.w, b.w)
    d = sub(b.p, a.p)
    if _norm(n) < ANGLE_TOL:
        return _norm(project(a.w, d))
    return abs(dot(d, n)) / _norm(n)


def _point_line_distance(x, a):
    return _norm(project(a.w, sub(x, a.p)))


def meet_point(a, b):
    """The point where axes ``a`` and ``b`` meet (the midpoint of their closest points), any scalar type."""
    n = cross(a.w, b.w)
    n2 = dot(n, n)
    d = sub(b.p, a.p)
    ta = dot(cross(d, b.w), n) / n2
    tb = dot(cross(d, a.w), n) / n2
    m = add(add(a.p, scale(ta, a.w)), add(b.p, scale(tb, b.w)))
    return (m[0] / 2, m[1] / 2, m[2] / 2)


def _revolute(*axes):
    return all(not a.prismatic for a in axes)


class _Checks:
    """The structure tests of one chain, with the reason of each failure (for the error message)."""

    def __init__(self, L):
        self.L = L

    def parallel(self, a, b):
        return _revolute(a, b) and _angle(a, b) < ANGLE_TOL

    def meet(self, a, b):
        return _revolute(a, b) and _angle(a, b) >= ANGLE_TOL and _line_distance(a, b) < LENGTH_TOL * self.L

    def on_axis(self, x, a):
        return not a.prismatic and _point_line_distance(x, a) < LENGTH_TOL * self.L

    def concurrent(self, a, b, c):
        if not (self.meet(a, b) and self.meet(b, c)):
            return False
        return self.on_axis(meet_point(a, b), c)

    def why_not_concurrent(self, a, b, c):
        names = f"{a.name}, {b.name}, {c.name}"
        kinds = [x.name for x in (a, b, c) if x.prismatic]
        if kinds:
            return f"the axes of {names} do not meet in one point ({kinds[0]} is prismatic)"
        for x, y in ((a, b), (b, c)):
            if _angle(x, y) < ANGLE_TOL:
                return f"the axes of {names} do not meet in one point ({x.name} and {y.name} are parallel)"
            if _line_distance(x, y) >= LENGTH_TOL * self.L:
                return (f"the axes of {names} do not meet in one point ({x.name} and {y.name} are "
                        f"{_line_distance(x, y):.4g} m apart)")
        return (f"the axes of {names} do not meet in one point (the axis of {c.name} passes "
                f"{_point_line_distance(meet_point(a, b), c):.4g} m from where {a.name} and {b.name} meet)")

    def why_not_parallel(self, a, b, c):
        names = f"{a.name}, {b.name}, {c.name}"
        for x in (a, b, c):
            if x.prismatic:
                return f"the axes of {names} are not parallel ({x.name} is prismatic)"
        for x, y in ((a, b), (b, c)):
            if _angle(x, y) >= ANGLE_TOL:
                return (f"the axes of {names} are not parallel ({x.name} and {y.name} are "
                        f"{math.degrees(math.asin(min(1.0, _angle(x, y)))):.4g} deg apart)")
        return ""


# ----------------------------------------------------------------------------
# the plans: families, their constants, and their solution steps (written for any backend)


@dataclass
class Plan:
    """How one chain is solved: the family, the rule for the positioning joints, inverted or not."""
    family: str                     # spherical wrist | three parallel axes | planar | positioning arm
    description: str                # the geometry the closed form rests on, in words
    inverted: bool = False          # solved as the inverted chain g^-1 = E_n^-1 ... E_1^-1
    rule: str | None = None         # positioning joints: bc_parallel | ab_parallel | ab_meet | bc_meet
    overdetermined: bool = False    # fewer joints than pose equations: candidates must be checked by FK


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


# ----------------------------------------------------------------------------
# detection


def _position_rule(chk, a, b, c):
    """The first positioning rule that applies to joints a, b, c, or None."""
    if _revolute(b, c) and chk.parallel(b, c) and (a.prismatic and abs(dot(a.w, b.w)) > ANGLE_TOL
                                                  or not a.prismatic and _angle(a, b) >= ANGLE_TOL):
        return "bc_parallel"
    if _revolute(a, b) and chk.parallel(a, b) and (c.prismatic and abs(dot(c.w, a.w)) > ANGLE_TOL
                                                  or not c.prismatic and _angle(a, c) >= ANGLE_TOL):
        return "ab_parallel"
    if chk.meet(a, b) and (c.prismatic or not chk.on_axis(meet_point(a, b), c)):
        return "ab_meet"
    if chk.meet(b, c) and (a.prismatic or not chk.on_axis(meet_point(b, c), a)):
        return "bc_meet"
    return None


_RULE_TEXT = {
    "bc_parallel": "the axes of {b} and {c} are parallel",
    "ab_parallel": "the axes of {a} and {b} are parallel",
    "ab_meet": "the axes of {a} and {b} meet",
    "bc_meet": "the axes of {b} and {c} meet",
}


def _try6(chk, axes, inverted, reasons):
    """A plan for a 6-joint chain read in this direction (``inverted``: from the tool, so the
    names come in reverse order), or None with the reasons appended."""
    a = axes
    if _revolute(*a[3:6]) and chk.concurrent(a[3], a[4], a[5]):
        rule = _position_rule(chk, a[0], a[1], a[2])
        if rule is not None:
            desc = (f"the axes of {a[3].name}, {a[4].name}, {a[5].name} meet in one point; "
                    + _RULE_TEXT[rule].format(a=a[0].name, b=a[1].name, c=a[2].name))
            return Plan("spherical wrist", desc, inverted, rule)
        reasons.append(f"the axes of {a[3].name}, {a[4].name}, {a[5].name} meet but those of {a[0].name}, "
                       f"{a[1].name}, {a[2].name} have no two consecutive ones parallel or meeting")
    else:
        reasons.append(chk.why_not_concurrent(a[3], a[4], a[5]))
    if _revolute(*a[0:6]) and chk.parallel(a[1], a[2]) and chk.parallel(a[2], a[3]):
        if (chk.meet(a[4], a[5]) and _angle(a[0], a[1]) >= ANGLE_TOL and _angle(a[4], a[1]) >= ANGLE_TOL):
            desc = (f"the axes of {a[1].name}, {a[2].name}, {a[3].name} are parallel; the axes of "
                    f"{a[4].name} and {a[5].name} meet")
            return Plan("three parallel axes", desc, inverted)
        reasons.append(f"the axes of {a[1].name}, {a[2].name}, {a[3].name} are parallel but {a[4].name} and "
                       f"{a[5].name} do not meet")
    else:
        reasons.append(chk.why_not_parallel(a[1], a[2], a[3]))
    return None


def detect(axes, p_M, L, name="the arm"):
    """The :class:`Plan` for the (reduced) chain ``axes`` (floats), else :class:`NoClosedFormError`."""
    chk = _Checks(L)
    n = len(axes)
    names = ", ".join(a.name for a in axes)
    if n == 6:
        reasons = []
        for inverted in (False, True):
            chain = [a.reversed() for a in reversed(axes)] if inverted else axes
            plan = _try6(chk, chain, inverted, reasons)
            if plan is not None:
                return plan
        raise NoClosedFormError(f"no closed-form IK for {name}: " + "; ".join(dict.fromkeys(r for r in reasons if r))
                                + "; use method='auto' (numeric IK)")
    if 2 <= n <= 4:
        rev = [a for a in axes if not a.prismatic]
        pri = [a for a in axes if a.prismatic]
        if 2 <= len(rev) <= 3 and len(pri) <= 1 and all(chk.parallel(rev[0], r) for r in rev[1:]) \
                and all(_angle(pa, rev[0]) < ANGLE_TOL for pa in pri):
            desc = (f"the axes of {', '.join(r.name for r in rev)} are parallel"
                    + (f"; {pri[0].name} slides along them" if pri else ""))
            return Plan("planar", desc, overdetermined=n < 6)
        if n == 3:
            rule = _position_rule(chk, *axes)
            if rule is not None:
                desc = _RULE_TEXT[rule].format(a=axes[0].name, b=axes[1].name, c=axes[2].name)
                return Plan("positioning arm", desc, rule=rule, overdetermined=True)
        raise NoClosedFormError(f"no closed-form IK for {name} ({names}): a closed form is known for planar arms "
                                f"and the SCARA (parallel revolute axes, a prismatic joint along them) and for "
                                f"3-joint positioning arms with two consecutive axes parallel or meeting; "
                                f"use method='auto' (numeric IK)")
    if n > 6:
        raise NoClosedFormError(f"no closed-form IK for {name}: it has {n} joints to solve and a closed form fixes "
                                f"at most 6; give the others' values with free={{NAME: VALUE}} (CLI --free NAME=VALUE)")
    raise NoClosedFormError(f"no closed-form IK for {name}: {n} joint(s) to solve; closed forms are offered for "
                            f"2-4 (planar, SCARA, positioning arms) and 6 joints; use method='auto' (numeric IK)")


# ----------------------------------------------------------------------------
# free joints: fold given joint values into the chain


def _motion(ax, v):
    """``E_ax(v)`` as ``(R, t)``: x -> R x + t."""
    if ax.prismatic:
        return ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), scale(v, ax.w)
    R = rotation_matrix(ax.w, math.cos(v), math.sin(v))
    return R, sub(ax.p, matvec(R, ax.p))


def reduce_chain(axes, free: dict):
    """Fold the given joints (``{index: value}``) into the chain.

    Returns ``(reduced_axes, left, right)`` with ``g_reduced = left^-1 g right^-1`` (rigid
    motions as ``(R, t)``, composed from the given joints): a given first joint multiplies
    from the left, any other from the right, carrying the axes after it along
    (``E_k E_j = (E_k E_j E_k^-1) E_k``).
    """
    I = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    left, right = (I, (0.0, 0.0, 0.0)), (I, (0.0, 0.0, 0.0))
    chain = list(axes)
    while chain and chain[0].index in free:          # E_k(v) g' = g
        Rk, tk = _motion(chain[0], free[chain[0].index])
        left = (matmul(left[0], Rk), add(matvec(left[0], tk), left[1]))
        chain.pop(0)
    out = []
    for k, ax in enumerate(chain):
        if ax.index not in free:
            out.append(ax)
            continue
        Rk, tk = _motion(ax, free[ax.index])          # g = ... E_k E_{k+1} ... = ... E'_{k+1} ... E_k
        chain[k + 1:] = [b.moved(Rk, tk) for b in chain[k + 1:]]
        # right <- E_k right (E_k is applied before the later, already moved, ones)
        right = (matmul(Rk, right[0]), add(matvec(Rk, right[1]), tk))
    return out, left, right


def reduce_target(B, axes, given: dict, R_g, p_g):
    """``g`` with the given leading and trailing joints taken off, for any backend.

    ``axes``: every joint's axis; ``given``: ``{index: value}`` of joints that are a prefix
    and/or a suffix of the chain (``g = E_1 .. E_k g' E_m .. E_n``).
    """
    R, p = R_g, p_g
    prefix = []
    for ax in axes:
        if ax.index not in given:
            break
        prefix.append(ax.index)
    suffix = sorted((k for k in given if k not in prefix), reverse=True)
    for k in prefix + suffix:
        ax, v = axes[k], given[k]
        if ax.prismatic:
            Rk, tk = IDENTITY, scale(v, ax.w)
        else:
            Rk = rotation_matrix(ax.w, B.cos(v), B.sin(v))
            tk = sub(ax.p, matvec(Rk, ax.p))
        Rkt = transpose(Rk)
        if k in prefix:          # g = E_k g'
            R, p = matmul(Rkt, R), matvec(Rkt, sub(p, tk))
        else:                    # g = g' E_k
            R = matmul(R, Rkt)
            p = sub(p, matvec(R, tk))
    return R, p


def reduced_target(R_g, p_g, left, right):
    """``left^-1 g right^-1`` for floats."""
    (RL, tL), (RR, tR) = left, right
    RLt = transpose(RL)
    R = matmul(matmul(RLt, R_g), transpose(RR))
    # g right^-1: p_g - R_g RR^T tR; then left^-1: RL^T (p - tL)
    p = sub(p_g, matvec(matmul(R_g, transpose(RR)), tR))
    return R, matvec(RLt, sub(p, tL))


# ----------------------------------------------------------------------------
# the analysis of one robot (cached) and the numeric solver


@dataclass
class Analysis:
    """A robot's closed form for a set of given joints: what :func:`ik_all` runs."""
    robot_name: str
    n: int
    free: tuple                     # indices of the given joints
    axes: list                      # the reduced chain (floats) for the reference values of the free joints
    p_M: tuple
    R_M: tuple
    L: float
    plan: Plan
    constants: object               # the plan's constants (floats)
    static: bool                    # the reduced axes do not depend on the free values (given joints first/last)
    full_axes: list                 # every joint's axis (floats)
    deviation: float = 0.0          # how far the geometry is from the exact structure (m or rad)

    @property
    def family(self) -> str:
        return self.plan.family + (" (inverted chain)" if self.plan.inverted else "")


def free_indices(robot, free):
    if not free:
        return {}
    if not isinstance(free, dict):
        raise SpecError("free must map joint names to values, e.g. free={'q7': 0.3}")
    names = robot.joint_names
    out = {}
    for name, value in free.items():
        if name not in names:
            raise SpecError(f"free: {robot.name} has no joint {name!r} (joints: {', '.join(names)})")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise SpecError(f"free: the value of {name!r} must be a number, got {value!r}") from None
        if not math.isfinite(v):
            raise SpecError(f"free: the value of {name!r} must be a finite number, got {value!r}")
        out[names.index(name)] = v
    return out


def _is_static(axes, free_idx):
    """The given joints are a prefix and/or a suffix of the chain: the reduced axes stay put."""
    idx = [a.index for a in axes]
    k = 0
    while k < len(idx) and idx[k] in free_idx:
        k += 1
    m = len(idx)
    while m > k and idx[m - 1] in free_idx:
        m -= 1
    return not any(i in free_idx for i in idx[k:m])


def analyze(robot, free=None) -> Analysis:
    """The closed form of ``robot`` with the joints in ``free`` given (their values only matter
    when a given joint sits inside the chain); cached per set of given joints."""
    from .compiled import check_numeric
    check_numeric(robot)
    free_idx = free_indices(robot, free)
    axes, (R_M, p_M) = chain_axes(robot)
    static = _is_static(axes, free_idx)
    key = ("ik", "closed_form", tuple(sorted(free_idx)))
    if static and key in robot.memo:
        return robot.memo[key]
    L = arm_size(axes, p_M)
    reduced, _, _ = reduce_chain(axes, free_idx if not static else {i: 0.0 for i in free_idx})
    given = f" with {', '.join(robot.joint_names[i] for i in sorted(free_idx))} given" if free_idx else ""
    plan = detect(reduced, p_M, L, name=f"{robot.name}{given}")
    K = constants(plan, reduced, p_M, L)
    out = Analysis(robot.name, robot.n, tuple(sorted(free_idx)), reduced, p_M, R_M, L, plan, K, static,
                   axes, _deviation(plan, K))
    if static:            # a given joint inside the chain moves the axes after it: analysed per call
        robot.memo[key] = out
    return out


def _deviation(plan, K):
    """The largest residual of the structure the plan assumes (0 for exact geometry)."""
    a = K.axes
    devs = [0.0]
    if plan.family == "spherical wrist":
        devs += [_point_line_distance(K.center, x) for x in a[3:6]]
    elif plan.family == "three parallel axes":
        devs += [_angle(a[1], x) for x in a[2:4]] + [_point_line_distance(K.center, x) for x in a[4:6]]
    elif plan.family == "planar":
        devs += [_angle(K.revolute[0], x) for x in K.revolute[1:]]
    if plan.rule in ("bc_parallel",):
        devs.append(_angle(a[1], a[2]))
    elif plan.rule == "ab_parallel":
        devs.append(_angle(a[0], a[1]))
    elif plan.rule == "ab_meet":
        devs += [_point_line_distance(K.o, x) for x in a[0:2]]
    elif plan.rule == "bc_meet":
        devs += [_point_line_distance(K.o, x) for x in a[1:3]]
    return max(devs)


@dataclass
class IKSolutions:
    """Every closed-form solution of one target.

    ``solutions``: (k, n) joint vectors (given joints included); ``within_limits``, ``notes``
    (singularities, meeting branches), ``position_errors`` [m] and ``rotation_errors`` [rad]
    per solution. Iterating, ``len`` and indexing go over ``solutions``.
    """
    robot: str
    solutions: np.ndarray
    within_limits: list
    notes: list
    position_errors: np.ndarray
    rotation_errors: np.ndarray
    family: str
    time_s: float
    candidates: int = 0             # what the closed form produced before the FK check and merging

    @property
    def count(self) -> int:
        return int(self.solutions.shape[0])

    @property
    def singular(self) -> list:
        return [bool(n) for n in self.notes]

    def __len__(self):
        return self.count

    def __iter__(self):
        return iter(self.solutions)

    def __getitem__(self, i):
        return self.solutions[i]

    def as_dict(self, robot_name=None) -> dict:
        return {"robot": robot_name or self.robot, "solutions": [[float(v) for v in q] for q in self.solutions],
                "within_limits": [bool(b) for b in self.within_limits], "count": self.count,
                "time_s": float(self.time_s), "family": self.family, "notes": [list(n) for n in self.notes]}


def _wrap(x: float) -> float:
    """Into (-pi, pi]."""
    y = math.remainder(x, TWO_PI)
    return math.pi if y <= -math.pi else y


def representative(q, revolute, lower, upper):
    """Revolute angles wrapped into (-pi, pi], or shifted by a multiple of 2 pi into the limits."""
    out = list(q)
    for i, rev in enumerate(revolute):
        if not rev:
            continue
        x = _wrap(out[i])
        lo, hi = lower[i], upper[i]
        if not (lo - 1e-12 <= x <= hi + 1e-12):
            for k in (1, -1, 2, -2, 3, -3):
                y = x + k * TWO_PI
                if lo - 1e-12 <= y <= hi + 1e-12:
                    x = y
                    break
        out[i] = x
    return out


def same_solution(a, b, revolute, tol=DUPLICATE_TOL) -> bool:
    for x, y, rev in zip(a, b, revolute):
        d = math.remainder(x - y, TWO_PI) if rev else x - y
        if abs(d) > tol:
            return False
    return True


#: candidates checked by one call of the mapped forward kinematics
_BATCH = 8


def _fk_batch(robot):
    """``fk`` mapped over :data:`_BATCH` configurations (one CasADi call; cached on the robot)."""
    key = ("ik", "closed_form_fk_map",)
    if key not in robot.memo:
        from ..functions import NumericFunction
        robot.memo[key] = NumericFunction(robot.function("fk").map(_BATCH), matrix=True)
    return robot.memo[key]


def _errors(T_q, T):
    """Position [m] and rotation [rad] errors of poses ``T_q`` (k, 4, 4) against ``T``."""
    pe = np.linalg.norm(T_q[:, :3, 3] - T[:3, 3], axis=1)
    Rd = np.einsum("kji,jl->kil", T_q[:, :3, :3], T[:3, :3])
    c = np.clip((np.trace(Rd, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    v = np.stack([Rd[:, 2, 1] - Rd[:, 1, 2], Rd[:, 0, 2] - Rd[:, 2, 0], Rd[:, 1, 0] - Rd[:, 0, 1]], axis=1)
    return pe, np.arctan2(np.linalg.norm(v, axis=1) / 2, c)


class _Verifier:
    """Forward kinematics, errors and Newton polishing with the robot's own (CasADi) functions."""

    def __init__(self, robot, T, position_only, free_idx):
        self.robot = robot
        self.T = T
        self.position_only = position_only
        self.solve_idx = [i for i in range(robot.n) if i not in free_idx]

    def fk(self, Q):
        """``T(q)`` of each row of ``Q`` (k, n), as (k, 4, 4)."""
        f = _fk_batch(self.robot)
        out = []
        for k in range(0, len(Q), _BATCH):
            block = np.zeros((_BATCH, self.robot.n))
            part = Q[k:k + _BATCH]
            block[:len(part)] = part
            M = f(block.T)
            out.append(M.reshape(4, _BATCH, 4).transpose(1, 0, 2)[:len(part)])
        return np.concatenate(out) if out else np.zeros((0, 4, 4))

    def errors(self, Q):
        T_q = self.fk(Q)
        pe, re = _errors(T_q, self.T)
        return T_q, pe, re

    def good(self, pe, re, tol):
        return pe < tol if self.position_only else max(pe, re) < tol

    def polish(self, q, tol):
        """Up to :data:`POLISH_STEPS` Newton steps from ``q`` (the best iterate is kept: near a
        singular configuration an early step may raise the error); returns ``(q, position error,
        rotation error)``."""
        from .. import lie
        from ..engines import NUMPY
        q = np.array(q, dtype=float)
        (Tq,), (pe,), (re,) = self.errors(q[None, :])
        best = (self._score(pe, re), q, pe, re)
        for _ in range(POLISH_STEPS):
            if self.good(pe, re, tol * 1e-2):
                break
            if self.position_only:
                J = np.asarray(self.robot.numeric("jacobian", frame="base")(q), dtype=float)[:3, self.solve_idx]
                e = self.T[:3, 3] - Tq[:3, 3]
            else:
                J = np.asarray(self.robot.numeric("jacobian", frame="body")(q), dtype=float)[:, self.solve_idx]
                e = lie.log_se3(lie.se3_inverse(Tq, NUMPY) @ self.T).reshape(-1)
            q = q.copy()
            q[self.solve_idx] += np.linalg.lstsq(J, e, rcond=1e-12)[0]
            (Tq,), (pe,), (re,) = self.errors(q[None, :])
            if not np.isfinite(pe + re):
                break
            if self._score(pe, re) < best[0]:
                best = (self._score(pe, re), q, pe, re)
        _, q, pe, re = best
        return q, float(pe), float(re)

    def _score(self, pe, re):
        return pe if self.position_only else max(pe, re)


def candidates(analysis, T, free_idx):
    """The raw closed-form candidates ``[(q, notes), ...]`` (full joint vectors) for the target ``T``."""
    a = analysis
    R_t = tuple(tuple(float(T[r, c]) for c in range(3)) for r in range(3))
    p_t = tuple(float(T[r, 3]) for r in range(3))
    R_g = matmul(R_t, transpose(a.R_M))                # g = T M^-1
    p_g = sub(p_t, matvec(R_g, a.p_M))
    B = FloatBackend()
    if a.static:
        K = a.constants
        R, p = reduce_target(B, a.full_axes, free_idx, R_g, p_g)
    else:
        reduced, left, right = reduce_chain(a.full_axes, free_idx)
        K = constants(a.plan, reduced, a.p_M, a.L)
        R, p = reduced_target(R_g, p_g, left, right)
    run(B, a.plan, K, R, p)
    out = []
    for pairs, notes in B.solutions:
        q = [0.0] * a.n
        for i, v in free_idx.items():
            q[i] = v
        for i, v in pairs:
            q[i] = float(v)
        out.append((q, notes))
    return out


def ik_all(robot, target, free=None, within_limits=False, position_only=False, tolerance=DEFAULT_TOLERANCE):
    """Every closed-form solution of ``T_world_tool(q) = target``; see the module docstring.

    Parameters
    ----------
    robot : Robot -- every parameter needs a value.
    target : (4, 4) array_like -- ``T_world_tool`` to reach (a rigid transform).
    free : dict, optional -- ``{joint name: value}`` for joints given rather than solved (a 7-DoF
        arm needs one).
    within_limits : bool -- keep only the solutions within the joint limits.
    position_only : bool -- check (and polish) the tool position only; the target's orientation
        still picks the representative where the position alone leaves a continuum.
    tolerance : float -- a candidate counts when its position error [m] and rotation error [rad]
        are below this after polishing (default 1e-10).

    Returns
    -------
    IKSolutions -- ``solutions`` (k, n); k = 0 for an unreachable target.

    Raises
    ------
    NoClosedFormError (a ``SpecError``) when no closed form applies; ``ValueError`` for a target
    that is not a finite rigid transform or a bad ``free``.
    """
    from .problem import check_target
    T = check_target(target)
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
        raise SpecError(f"tolerance must be a positive number, got {tolerance!r}")
    a = analyze(robot, free)
    free_idx = free_indices(robot, free)
    _fk_batch(robot)                                   # built once, before the clock
    start = time.perf_counter()
    raw = candidates(a, T, free_idx)
    ver = _Verifier(robot, T, position_only, free_idx)
    revolute = [j.type.value != "prismatic" for j in robot.coordinates]
    lower, upper = robot.lower, robot.upper
    kept, notes, perr, rerr = [], [], [], []
    Q = np.array([q for q, _ in raw], dtype=float).reshape(len(raw), robot.n)
    _, pes, res = ver.errors(Q)
    for (q, nts), pe, re in zip(raw, pes.tolist(), res.tolist()):
        if not ver.good(pe, re, tolerance * 1e-2):
            q, pe, re = ver.polish(q, tolerance)
            q = q.tolist()
            if not ver.good(pe, re, tolerance):
                continue
        q = representative(q, revolute, lower, upper)
        dup = next((k for k, other in enumerate(kept) if same_solution(q, other, revolute)), None)
        if dup is not None:
            notes[dup] = list(dict.fromkeys(notes[dup] + nts))
            continue
        kept.append(q)
        notes.append(nts)
        perr.append(pe)
        rerr.append(re)
    inside = [_inside(q, lower, upper) for q in kept]
    if within_limits:
        sel = [k for k, ok in enumerate(inside) if ok]
        kept, notes, perr, rerr, inside = ([x[k] for k in sel] for x in (kept, notes, perr, rerr, inside))
    sols = np.array(kept, dtype=float).reshape(len(kept), robot.n)
    return IKSolutions(robot.name, sols, inside, notes, np.array(perr), np.array(rerr), a.family,
                       time.perf_counter() - start, candidates=len(raw))


def _inside(q, lower, upper, tol=1e-12):
    return all(lo - tol <= x <= hi + tol for x, lo, hi in zip(q, lower, upper))
