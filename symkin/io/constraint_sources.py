"""Where constraints come from: a spec's ``constraints:`` section, ``symkin.load(..., contacts=[...])``,
and MJCF ``<equality>`` (:mod:`symkin.io.mjcf_equalities`); the constraints themselves are
:mod:`symkin.constraints`.

Spec entries (docs/spec.md, "Closed loops and contacts")::

    constraints:
      - {name: loop, type: point, a: tool, b: world, b_offset: {xyz: [d, 0, 0]}, axes: [x, y]}
      - {type: pose, a: link3, b: link6, a_offset: {xyz: [0.1, 0, 0], rpy: [0, 0, 0]}}
      - {type: joint, a: q4, b: q2, polynomial: [0, -1]}      # q4 = 0 - 1 * q2
    actuated: [q1]
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from ..constraints.coordinates import axes_of
from ..constraints.model import TYPES, WORLD, Constraint
from ..errors import SpecError, brief
from ..suggest import did_you_mean
from .expr import parse_value

KEYS = {"name", "type", "a", "b", "a_offset", "b_offset", "axes", "polynomial", "description"}


def from_spec(entries, symbols) -> list[Constraint]:
    """The ``constraints:`` list of a spec (values may use the spec's parameters)."""
    from .spec import _keys, _mapping, _pose          # spec.py imports this module
    if not isinstance(entries, list):
        raise SpecError("constraints: expected a list of constraints")
    out, names = [], set()
    for k, e in enumerate(entries):
        f = f"constraints[{k}]"
        e = _mapping(e, f)
        _keys(e, KEYS, f)
        kind = e.get("type")
        if kind not in TYPES:
            raise SpecError(f"{f}.type: {brief(kind)} is not one of {', '.join(TYPES)}")
        name = e.get("name", f"c{k + 1}")
        if not isinstance(name, str) or not name.isidentifier():
            raise SpecError(f"{f}.name: {brief(name)} is not an identifier")
        if name in names:
            raise SpecError(f"{f}.name: {name!r} is used twice")
        names.add(name)
        for role in ("a", "b"):
            v = e.get(role)
            if v is not None and not isinstance(v, str):
                raise SpecError(f"{f}.{role}: {brief(v)} is not a frame name")
        if not e.get("a"):
            raise SpecError(f"{f}.a: missing (the frame, or for type joint the joint, the constraint holds)")
        b = e.get("b", WORLD if kind != "joint" else None)
        c = Constraint(name=name, type=kind, a=e["a"], b=None if b == WORLD and kind != "joint" else b, origin="spec")
        if kind == "joint":
            for key in ("a_offset", "b_offset"):
                if key in e:
                    raise SpecError(f"{f}.{key}: a joint constraint couples joint values; it has no offsets")
            poly = e.get("polynomial", [0, 1])
            if not isinstance(poly, list) or not poly or len(poly) > 5:
                raise SpecError(f"{f}.polynomial: a list of 1 to 5 coefficients c0, c1, ... (q_a = c0 + c1 q_b + ...)")
            c.polynomial = tuple(parse_value(x, f"{f}.polynomial[{i}]", symbols) for i, x in enumerate(poly))
        else:
            if "polynomial" in e:
                raise SpecError(f"{f}.polynomial: only a joint constraint has a polynomial")
            for key in ("a_offset", "b_offset"):
                if key in e:
                    setattr(c, key, _pose(e[key], f"{f}.{key}", symbols))
        if "axes" in e:
            c.axes = axes_of(kind, e["axes"], f"{f}.axes")
        out.append(c)
    return out


def parse_contacts(contacts) -> list[tuple]:
    """``["foot", "hand:pose"]`` or ``{"foot": [x, y, z]}`` -> ``[(frame, kind, point or None)]``."""
    if contacts is None:
        return []
    if isinstance(contacts, str):
        contacts = [c for c in contacts.split(",") if c.strip()]
    items = contacts.items() if isinstance(contacts, dict) else [(c, None) for c in contacts]
    out = []
    for spec, point in items:
        frame, _, kind = str(spec).strip().partition(":")
        kind = kind or "point"
        if kind not in ("point", "pose"):
            raise SpecError(f"contacts: {spec!r}: a contact is FRAME or FRAME:point or FRAME:pose")
        if point is not None:
            try:
                point = [float(x) for x in point]
            except (TypeError, ValueError):
                point = None
            if point is None or len(point) != 3:
                raise SpecError(f"contacts: {frame}: the contact point is three numbers x, y, z")
        out.append((frame, kind, point))
    return out


def add_contacts(robot, contacts):
    """The robot with a contact per item: the frame held at a world point (default: where it is at
    q = 0, or at the neutral configuration of a robot with multi-DoF joints; a pose contact holds its
    orientation there too)."""
    items = parse_contacts(contacts)
    if not items:
        return robot
    from .. import kinematics as kin
    from ..engines import NUMPY
    names = set(robot.link_names)
    made = []
    poses = None
    for frame, kind, point in items:
        if frame not in names:
            shown = ", ".join(sorted(names)[:12]) + (", ..." if len(names) > 12 else "")
            raise SpecError(f"contacts: {frame!r} is not a frame of {robot.name}{did_you_mean(frame, sorted(names))} "
                            f"(frames: {shown})")
        if robot.multi_dof:           # at the neutral configuration (a floating base: at the origin, upright)
            if poses is None:
                chain = kin.compile_chain(robot, NUMPY, numeric=True)
                poses = (chain, kin.body_poses(chain, robot.neutral())[1])
            T = sp.Matrix(np.asarray(kin.frame_pose(poses[0], poses[1], frame), dtype=float).tolist())
        else:
            T = sp.Matrix(robot.forward_kinematics(numeric=True, link=frame).subs({s: 0 for s in robot.q}))
        if point is not None:
            T[0:3, 3] = sp.Matrix([sp.Float(x) for x in point])
        if kind == "point":
            T[0:3, 0:3] = sp.eye(3)
        made.append(Constraint(name=f"contact_{frame}".replace("/", "_"), type=kind, a=frame, b=None,
                               b_offset=T, origin="contact"))
    robot.constraints = list(robot.constraints) + made
    robot.source += "\n# contacts: " + ", ".join(f"{f}:{k}{'' if p is None else p}" for f, k, p in items)
    return robot


def spec_constraints(robot, entries, actuated, symbols):
    """Attach a spec's ``constraints:`` and ``actuated:`` to its robot (checked by :func:`closing`)."""
    robot.constraints = from_spec(entries, symbols)
    if actuated is not None:
        if not isinstance(actuated, list) or not all(isinstance(a, str) for a in actuated):
            raise SpecError("actuated: a list of joint names")
        if not robot.constraints:
            raise SpecError("actuated: only a robot with constraints names its actuated joints")
        robot.actuated = list(actuated)
    return robot


def closing(robot, contacts=None, actuated=None, ignore=False):
    """The loaded robot's constraints finished: ``ignore`` (``--ignore-constraints``) leaves them out with a
    note, ``contacts`` adds contacts, ``actuated`` names the independent coordinates; then checked
    (:func:`symkin.constraints.coordinates.finish`: an MJCF's redundant rows are left out with a note)."""
    from ..constraints.coordinates import finish
    if ignore and robot.constraints:
        names = ", ".join(c.name for c in robot.constraints)
        robot.notes.append(f"--ignore-constraints: the constraints {names} are left out; this is the open tree")
        robot.constraints, robot.actuated = [], []
    elif ignore and not any("--ignore-constraints" in n for n in robot.notes):
        robot.notes.append("--ignore-constraints: the description has no constraints to leave out")
    add_contacts(robot, contacts)
    if actuated is not None:
        items = [a.strip() for a in actuated.split(",")] if isinstance(actuated, str) else [str(a) for a in actuated]
        items = [a for a in items if a]
        if not robot.constraints:
            raise SpecError(f"--actuated: {robot.name} has no constraints (closed loops or contacts): "
                            f"every joint is actuated")
        robot.actuated = items
    if robot.constraints:
        finish(robot, "error" if all(c.origin == "spec" for c in robot.constraints) else "drop")
    return robot
