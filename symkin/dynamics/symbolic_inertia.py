"""Symbolic inertial parameters: every link's mass, centre of mass and inertia as symbols.

:func:`with_symbolic_inertia` (``robot.with_symbolic_inertia()``, ``symkin.load(..., symbolic_inertia=True)``,
``symkin derive ROBOT --symbolic-inertia``) replaces, for each link with mass or inertia, its

* mass by ``m<i>``;
* centre of mass, in the link frame, by ``(cx<i>, cy<i>, cz<i>)``;
* inertia about the centre of mass, in link axes, by ``Ixx<i>, Iyy<i>, Izz<i>, Ixy<i>, Ixz<i>, Iyz<i>``

(the barycentric form the spec itself uses; ``i`` is the joint's position, 1-based). They print as
``m_1``, ``cx_1``, ``Ixx_1``. Each symbol gets the spec's value as its parameter value, so
``numeric=True`` (``--numeric``) and every compiled function give the spec's numbers back; the
motors' rotor inertia and gear ratio and the friction stay as the spec gives them. A link that
already has exactly such a parameter (planar2r's mass ``m1``) keeps it; a name already taken by
another parameter gets a prime (``m1'``).
"""
from __future__ import annotations

import copy
import dataclasses

import sympy as sp

from ..model import Inertial
from ..symbols import parameter_symbol

INERTIA_NAMES = (("Ixx", 0, 0), ("Iyy", 1, 1), ("Izz", 2, 2), ("Ixy", 0, 1), ("Ixz", 0, 2), ("Iyz", 1, 2))


def with_symbolic_inertia(robot):
    """A copy of ``robot`` whose links' inertial parameters are symbols (module doc)."""
    values = dict(robot.parameter_values)
    params = dict(robot.parameters)
    taken = {s.name for s in params} | {j.name for j in robot.joints}

    def value(x):
        x = sp.sympify(x).xreplace({s: sp.Float(v) for s, v in values.items()})
        return float(x) if x.is_number else None

    def symbol(name, current):
        current = sp.sympify(current)
        if isinstance(current, sp.Symbol) and current.name == name and current in params:
            return current                      # the spec's own symbol: keep it
        while name in taken:
            name += "'"
        taken.add(name)
        s = parameter_symbol(name)
        params[s] = value(current)
        return s

    joints = []
    for i, j in enumerate(robot.joints):
        L = j.link
        if L.mass == 0 and all(x == 0 for x in L.inertia):
            joints.append(j)
            continue
        k = i + 1
        m = symbol(f"m{k}", L.mass)
        com = sp.Matrix([symbol(f"c{a}{k}", L.com[n]) for n, a in enumerate("xyz")])
        inertia = sp.zeros(3, 3)
        for name, r, c in INERTIA_NAMES:
            inertia[r, c] = inertia[c, r] = symbol(f"{name}{k}", L.inertia[r, c])
        joints.append(dataclasses.replace(j, link=Inertial(m, com, inertia)))
    new = copy.copy(robot)
    new.joints = joints
    # the spec's parameters that only the replaced inertials used are gone (planar2r's lc1, I1)
    used = set(robot.kinematic_symbols()) | set(sp.Matrix(robot.gravity).free_symbols)
    for j in joints:
        for x in [j.motor_inertia, j.gear_ratio, j.viscous, j.coulomb, j.coulomb_negative, j.friction_offset,
                  j.link.mass] + list(j.link.com) + list(j.link.inertia):
            if x is not None:
                used |= sp.sympify(x).free_symbols
    new.parameters = {s: v for s, v in params.items() if s in used}
    new.source = robot.source + "\n# symbolic inertia"
    return new
