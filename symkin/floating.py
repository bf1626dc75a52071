"""Floating-base models: any robot put on a free-flyer joint, and the configuration-space operations
of a robot with multi-DoF joints (``neutral``, ``random_configuration``, ``integrate``, ``difference``)
over its ``nq`` configuration entries and ``nv`` velocity entries (:mod:`symkin.joints`)."""
from __future__ import annotations

import copy
import dataclasses

import numpy as np
import sympy as sp

from . import joints as J
from .engines import NUMPY
from .model import Inertial, Joint, JointType, Link, Mimic

ROOT_JOINT = "root_joint"      # Pinocchio's name for the free-flyer it adds


def float_base(robot, inertial: Inertial | None = None, name: str = ROOT_JOINT):
    """A copy of ``robot`` on a free-flyer joint: ``q = [x, y, z, qx, qy, qz, qw, q_robot]``.

    The floating body is the robot's base (its link frame is the old world frame, placed by the old
    ``base`` transform at the neutral configuration); ``inertial`` is its mass (a description's base
    link; a spec's base has none). Frames fixed to the base move with it.
    """
    if robot.floating:
        return robot
    new = copy.copy(robot)
    root = Joint(name=name, type=JointType.FREE, twist=sp.zeros(6, 1), pre=robot.base, post=sp.eye(4),
                 link=inertial or Inertial.zero(), link_name=robot.base_link or "base", parent=-1,
                 table={"urdf_type": "floating"})
    shifted = []
    for j in robot.joints:
        m = None if j.mimic is None else Mimic(j.mimic.master + 1, j.mimic.multiplier, j.mimic.offset)
        shifted.append(dataclasses.replace(j, parent=j.parent + 1, mimic=m))
    new.joints = [root] + shifted
    new.links = [Link(lk.name, lk.joint + 1, lk.offset) for lk in robot.links]
    new.base = sp.eye(4)
    new.notes = list(robot.notes) + [f"floating base: free-flyer joint {name!r} (q: x, y, z, qx, qy, qz, qw)"]
    new.source = robot.source + "\n# floating base\n"
    return new


# ---------------------------------------------------------------------------- configuration space


def _segments(robot):
    """``(joint, q slice, v slice)`` of every coordinate joint."""
    out, iq, iv = [], 0, 0
    for j in robot.coordinates:
        out.append((j, slice(iq, iq + j.nq), slice(iv, iv + j.nv)))
        iq, iv = iq + j.nq, iv + j.nv
    return out


def check_q(robot, q, what="q"):
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.size != robot.nq:
        raise ValueError(f"{what} has {q.size} entries; {robot.name} has nq = {robot.nq}"
                         + (f" (nv = {robot.nv})" if robot.nq != robot.nv else ""))
    return q


def check_v(robot, v, what="v"):
    v = np.asarray(v, dtype=float).reshape(-1)
    if v.size != robot.nv:
        raise ValueError(f"{what} has {v.size} entries; {robot.name} has nv = {robot.nv}"
                         + (f" (nq = {robot.nq})" if robot.nq != robot.nv else ""))
    return v


def unit_errors(robot, q, tol=1e-6):
    """``[(joint name, norm)]`` of the quaternions (and ``cos, sin`` pairs) of ``q`` that are not unit."""
    out = []
    for j, sq, _ in _segments(robot):
        if j.multi_dof:
            qs = q[sq]
            for a, b in J.unit_parts(j.type):
                nrm = float(np.linalg.norm(qs[a:b]))
                if not abs(nrm - 1.0) <= tol:
                    out.append((j.name, nrm))
    return out


def neutral(robot) -> np.ndarray:
    """The neutral configuration: 0 for 1-DoF joints, the identity of each multi-DoF joint's group."""
    return np.array([x for j, _, _ in _segments(robot)
                     for x in (J.neutral(j.type) if j.multi_dof else [0.0])])


def random_configuration(robot, rng=None, box: float = 1.0) -> np.ndarray:
    """A random ``q``: 1-DoF joints uniform within their limits (``[-pi, pi]`` where unlimited),
    positions of multi-DoF joints uniform in ``[-box, box]``, rotations uniform."""
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    out = []
    for j, _, _ in _segments(robot):
        if j.multi_dof:
            out.extend(J.random_configuration(j.type, rng, box))
        else:
            lo = -np.pi if j.lower is None else float(j.lower)
            hi = np.pi if j.upper is None else float(j.upper)
            out.append(float(rng.uniform(lo, hi)))
    return np.array(out)


def integrate(robot, q, v, E=NUMPY):
    """``q (+) v`` (Pinocchio's ``integrate``): 1-DoF joints add, multi-DoF joints move on their group."""
    out = []
    for j, sq, sv in _segments(robot):
        if j.multi_dof:
            out.extend(J.integrate(E, j.type, list(q[sq]), list(v[sv])))
        else:
            out.append(q[sq][0] + v[sv][0])
    return out


def difference(robot, q0, q1, E=NUMPY):
    """``q1 (-) q0``, the ``v`` with ``integrate(q0, v) = q1`` (Pinocchio's ``difference``)."""
    out = []
    for j, sq, sv in _segments(robot):
        if j.multi_dof:
            out.extend(J.difference(E, j.type, list(q0[sq]), list(q1[sq])))
        else:
            out.append(q1[sq][0] - q0[sq][0])
    return out


def tangent_map(robot, q, E):
    """``d (q (+) dv) / d dv`` at 0, ``nq x nv`` in engine ``E`` (identity blocks for 1-DoF joints)."""
    rows = [[0] * robot.nv for _ in range(robot.nq)]
    for j, sq, sv in _segments(robot):
        if j.multi_dof:
            block = J.tangent_map(E, j.type, [q[k] for k in range(sq.start, sq.stop)])
            for r, row in enumerate(block):
                for c, x in enumerate(row):
                    rows[sq.start + r][sv.start + c] = x
        else:
            rows[sq.start][sv.start] = 1
    return E.matrix(rows)


def fixed_base(robot):
    """The limbs of a floating-base ``robot`` on a fixed base: its free-flyer removed, the base body's
    frame as the world frame (the inverse of :func:`float_base`). Frames on the base body stay on it.

    What ``symkin derive`` prints a floating robot's kinematics relative to its base with; raises
    ``ValueError`` unless the first joint is the only multi-DoF one.
    """
    if not robot.floating:
        raise ValueError(f"{robot.name} has no free-flyer base")
    root = robot.joints[0]
    if root.post != sp.eye(4):
        raise ValueError(f"{robot.name}: the free-flyer {root.name!r} has a constant transform after its motion")
    rest = [j for j in robot.joints[1:] if j.multi_dof]
    if rest:
        raise ValueError(f"{robot.name}: joint {rest[0].name!r} is {rest[0].type.value} (several DoF)")
    new = copy.copy(robot)
    shifted = []
    for j in robot.joints[1:]:
        m = None if j.mimic is None else Mimic(j.mimic.master - 1, j.mimic.multiplier, j.mimic.offset)
        shifted.append(dataclasses.replace(j, parent=j.parent - 1, mimic=m))
    new.joints = shifted
    new.links = [Link(lk.name, lk.joint - 1, lk.offset) for lk in robot.links]
    new.base = sp.eye(4)
    new.base_link = root.link_name or new.base_link
    new.notes = [n for n in robot.notes if not n.startswith("floating base:")]
    new.source = robot.source + "\n# fixed base\n"
    return new
