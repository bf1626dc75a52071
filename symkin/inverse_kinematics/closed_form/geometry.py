"""The geometry of a chain's joint axes, for the closed-form IK: the axes at the home pose, the
tests of which axes are parallel or meet, the family a chain belongs to (:func:`detect`, or
:class:`NoClosedFormError` naming the axes that fail), and the folding of given joints into the
chain (a 7-DoF arm with one joint given). The solution steps are :mod:`.closed_form`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


from ...errors import SpecError
from .subproblems import (add, cross, dot, matmul, matvec, norm2, project,
                             rotation_matrix, scale, sub, transpose)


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
    from ...model import JointType
    key = ("ik", "closed_form_axes", bool(symbolic))

    def compute():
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
        return (axes, (R_M, p_M))
    return robot.memo.get(key, compute)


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


def _names(axes):
    return ", ".join(x.name for x in sorted(axes, key=lambda x: x.index))


def _why_no_rule(chk, a, b, c):
    """Why no positioning rule applies to joints a, b, c (after "the axes of ... meet but")."""
    names = f"{a.name}, {b.name}, {c.name}"
    if _revolute(a, b, c) and chk.parallel(a, b) and chk.parallel(b, c):
        return f"those of {names} are all parallel (they cannot move the wrist point along them)"
    if chk.meet(a, b) or chk.meet(b, c) or chk.parallel(a, b) or chk.parallel(b, c):
        return (f"of {names} the consecutive ones that are parallel or meet do not leave the third to place the "
                f"wrist point (a prismatic joint normal to the parallel axes, or the third axis through "
                f"the meeting point)")
    return f"those of {names} have no two consecutive ones parallel or meeting"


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
        if _revolute(*a[0:3]) and chk.concurrent(a[0], a[1], a[2]):
            first, last = sorted((a[0:3], a[3:6]), key=lambda t: min(x.index for x in t))
            reasons.append(f"the axes of {_names(first)} meet in one point and so do those of {_names(last)}: the "
                           f"two points stay a fixed distance apart, so a reachable pose has a continuum of "
                           f"solutions (the arm turning about the line through the two points)")
        else:
            reasons.append(f"the axes of {a[3].name}, {a[4].name}, {a[5].name} meet but "
                           + _why_no_rule(chk, a[0], a[1], a[2]))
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
