"""What an MJCF file says beyond the tree: ``<equality>`` read as constraints, and every other element
that changes MuJoCo's dynamics either modelled or named (``robot.notes`` and one warning line each).

Read from MuJoCo's compiled model (so defaults and classes are MuJoCo's):

* ``<connect>`` -> ``point``: ``anchor`` on body1 (its frame) on the point of body2 (default the world)
  that coincides with it at the reference configuration ``qpos0`` (MuJoCo's rule); with sites, the two
  site origins;
* ``<weld>`` -> ``pose``: body2 held at ``relpose`` in body1 (default: as at ``qpos0``), the rows at
  ``anchor``; with sites, the two site frames; ``torquescale="0"`` keeps the position rows only;
* ``<joint>`` -> ``joint``: ``q1 - ref1 = c0 + c1 (q2 - ref2) + ... + c4 (q2 - ref2)^4`` (``polycoef``);
* ``<tendon>``, ``<flex>``, ``<distance>`` equalities: an error (symkin has no tendons or flexes);
  ``--ignore-constraints`` loads the open tree instead.

MuJoCo's equality constraints are soft (``solref``, ``solimp``); symkin's are exact (rigid).
Inactive equalities (``active="false"``) are left out with a note. Modelled options:
``<flag gravity="disable">`` (gravity 0), ``damper="disable"`` (no joint damping),
``frictionloss="disable"`` (no Coulomb friction), ``equality``/``constraint="disable"`` (no
equality read), the other flags (``contact="disable"``, ``energy="enable"``, ...: a warning
names them; they do not change what symkin computes), ``gravcomp`` (the force ``-c m g`` at each body's centre of mass, in ``g(q)``:
:mod:`symkin.dynamics.gravcomp`). Named and not modelled: tendons, fluid forces (``density``,
``viscosity``, ``wind``), actuators whose force depends on the state (position or velocity servos,
``biasprm``), with activation dynamics, or on a tendon or site transmission.
"""
from __future__ import annotations

import warnings

import numpy as np
import sympy as sp

from ..constraints.model import Constraint
from ..errors import SpecError, SpecWarning
from ..sympy_helpers import homogeneous, number

_EQ = {0: "connect", 1: "weld", 2: "joint", 3: "tendon", 4: "flex"}


def _quat(q):
    from .mjcf import _quat_matrix              # mjcf.py imports this module
    return _quat_matrix(np.asarray(q, dtype=float))


def _warn(robot, text, warn=True):
    robot.notes.append(text)
    if warn:
        warnings.warn(text, SpecWarning)


def read_options(robot, m, basename):
    """The ``<option>`` flags and the elements symkin does not model (see the module docstring)."""
    import mujoco
    D = mujoco.mjtDisableBit
    off = int(m.opt.disableflags)
    modelled = []
    if off & int(D.mjDSBL_GRAVITY):
        robot.gravity = sp.zeros(3, 1)
        modelled.append('gravity="disable" (gravity 0)')
    if off & int(D.mjDSBL_DAMPER):
        for j in robot.joints:
            j.viscous = sp.Integer(0)
        modelled.append('damper="disable" (no joint damping)')
    if off & int(D.mjDSBL_FRICTIONLOSS):
        for j in robot.joints:
            j.coulomb = sp.Integer(0)
            j.coulomb_negative = None
        modelled.append('frictionloss="disable" (no Coulomb friction)')
    if modelled:
        robot.notes.append(f"{basename}: <flag> modelled: " + ", ".join(modelled))
    others = _other_flags(m, off)
    if others:
        _warn(robot, f"{basename}: <flag> {', '.join(others)} not modelled: symkin has no contacts, joint-limit or "
                     f"actuator forces and no solver, so its quantities are those of the rigid model either way")
    _gravcomp(robot, m, basename)
    if m.ntendon:
        names = [m.tendon(t).name or f"tendon{t}" for t in range(m.ntendon)]
        _warn(robot, f"{basename}: tendons {', '.join(names[:6])}{' ...' if len(names) > 6 else ''} are not "
                     f"modelled (their length limits, stiffness, damping and actuation are left out)")
    if m.opt.density > 0 or m.opt.viscosity > 0:
        _warn(robot, f"{basename}: fluid forces (density {m.opt.density:g}, viscosity {m.opt.viscosity:g}, "
                     f"wind {list(map(float, m.opt.wind))}) are not modelled")
    changing, plain = [], []
    for a in range(m.nu):
        name = m.actuator(a).name or f"actuator{a}"
        trn = int(m.actuator_trntype[a])
        if any(m.actuator_biasprm[a] != 0) or int(m.actuator_dyntype[a]) != 0 or trn not in (0, 1):
            changing.append(name)
        else:
            plain.append(name)
    if changing:
        _warn(robot, f"{basename}: actuators {', '.join(changing[:6])}{' ...' if len(changing) > 6 else ''} "
                     f"are not modelled: their force depends on the state (servo bias, activation) or acts "
                     f"through a tendon or site; tau is the joint torque they would produce")
    if plain:
        robot.notes.append(f"{basename}: actuators {', '.join(plain[:6])}{' ...' if len(plain) > 6 else ''} are "
                           f"motors on joints: tau = gear * ctrl")
    return robot


def _gravcomp(robot, m, basename):
    """``gravcomp``: the compensation force ``-c m g`` at the body's centre of mass, in ``g(q)``
    (:mod:`symkin.dynamics.gravcomp`); a body outside the model is named, a compensation routed to the
    actuators (``actuatorgravcomp``) too (it is then not a passive force)."""
    frames = set(robot.link_names)
    modelled, outside = [], []
    for b in range(1, m.nbody):
        c = float(m.body_gravcomp[b])
        if c == 0 or m.body_mass[b] == 0:
            continue
        name = m.body(b).name or f"body{b}"
        if name not in frames:
            outside.append(name)
            continue
        point = sp.Matrix([number(float(x)) for x in m.body_ipos[b]])      # the centre of mass, body frame
        robot.gravity_compensation = list(robot.gravity_compensation) + [(name, point, number(c * float(m.body_mass[b])))]
        modelled.append(f"{name} ({c:g})")
    if modelled:
        robot.notes.append(f"{basename}: gravcomp modelled (the force -gravcomp m g at each body's centre of mass, "
                           f"in g(q)): {', '.join(modelled[:6])}{' ...' if len(modelled) > 6 else ''}")
    routed = [m.joint(j).name or f"joint{j}" for j in range(m.njnt)
              if hasattr(m, "jnt_actgravcomp") and m.jnt_actgravcomp[j]]
    if routed:
        _warn(robot, f"{basename}: actuatorgravcomp of {', '.join(routed[:6])}: MuJoCo routes the compensation "
                     f"through the actuators (clamped by their force ranges); symkin models it as passive")
    if outside:
        robot.notes.append(f"{basename}: gravcomp of bodies outside the model (no effect on it): {', '.join(outside[:6])}")


#: the <flag> bits modelled (or read) above
_READ = ("mjDSBL_GRAVITY", "mjDSBL_DAMPER", "mjDSBL_FRICTIONLOSS", "mjDSBL_EQUALITY", "mjDSBL_CONSTRAINT")


def _other_flags(m, off):
    """``contact="disable"``, ``energy="enable"``, ...: the flags set away from MuJoCo's defaults that
    symkin does not read."""
    import mujoco
    out = []
    for name in dir(mujoco.mjtDisableBit):
        if name.startswith("mjDSBL_") and name not in _READ and off & int(getattr(mujoco.mjtDisableBit, name)):
            out.append(f'{name[7:].lower()}="disable"')
    on = int(m.opt.enableflags)
    for name in dir(mujoco.mjtEnableBit):
        if name.startswith("mjENBL_") and on & int(getattr(mujoco.mjtEnableBit, name)):
            out.append(f'{name[7:].lower()}="enable"')
    return out


def read_equalities(robot, m, basename, ignore=False):
    """``robot.constraints`` from the ``<equality>`` elements (see the module docstring)."""
    import mujoco
    D = mujoco.mjtDisableBit
    if m.neq == 0:
        return robot
    if ignore:
        robot.notes.append(f"{basename}: --ignore-constraints: the {m.neq} <equality> constraint(s) are left out; "
                           f"this is the open tree")
        return robot
    if int(m.opt.disableflags) & (int(D.mjDSBL_EQUALITY) | int(D.mjDSBL_CONSTRAINT)):
        robot.notes.append(f"{basename}: <flag equality/constraint=\"disable\">: the {m.neq} <equality> "
                           f"constraint(s) are off in MuJoCo, and left out")
        return robot
    frames = set(robot.link_names)
    joints = {j.name for j in robot.joints}
    body_name = [(m.body(b).name or f"body{b}") for b in range(m.nbody)]
    body_name[0] = "world"
    out, skipped = [], []
    for e in range(m.neq):
        kind = _EQ.get(int(m.eq_type[e]), f"type{int(m.eq_type[e])}")
        name = m.eq(e).name or f"equality{e}"
        if kind not in ("connect", "weld", "joint"):
            raise SpecError(f"{basename}: <equality> {name!r} is a <{kind}> constraint, which symkin does not "
                            f"model (it has no tendons or flexes); --ignore-constraints loads the open tree")
        if not m.eq_active0[e]:
            skipped.append(f"{name} (inactive)")
            continue
        data = np.asarray(m.eq_data[e], dtype=float)
        o1, o2 = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        if kind == "joint":
            j1 = m.joint(o1).name or f"joint{o1}"
            j2 = None if o2 < 0 else (m.joint(o2).name or f"joint{o2}")
            missing = [j for j in (j1, j2) if j is not None and j not in joints]
            if missing:
                skipped.append(f"{name} (joint {missing[0]} is not a joint of the model)")
                continue
            coef = list(data[0:5])
            while len(coef) > 1 and coef[-1] == 0:
                coef.pop()
            if j2 is None:
                coef = coef[:1]
            out.append(Constraint(name=name, type="joint", a=j1, b=j2,
                                  polynomial=tuple(number(float(c)) for c in coef), origin="mjcf"))
            continue
        sites = int(m.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE)
        if sites:
            b1, b2 = int(m.site_bodyid[o1]), int(m.site_bodyid[o2])
            T1 = homogeneous(_quat(m.site_quat[o1]), m.site_pos[o1])
            T2 = homogeneous(_quat(m.site_quat[o2]), m.site_pos[o2])
        else:
            b1, b2 = o1, o2
            if kind == "connect":
                T1, T2 = homogeneous(np.eye(3), data[0:3]), homogeneous(np.eye(3), data[3:6])
            else:                  # weld: body2 at relpose in body1, the rows at the anchor (in body2)
                anchor = homogeneous(np.eye(3), data[0:3])
                T1, T2 = homogeneous(_quat(data[6:10]), data[3:6]) * anchor, anchor
        n1, n2 = body_name[b1], body_name[b2]
        missing = [n for n in (n1, n2) if n != "world" and n not in frames]
        if missing:
            skipped.append(f"{name} (body {missing[0]} is not part of the model)")
            continue
        if n1 == "world":                    # the world first: swap, so that a is a frame of the robot
            n1, n2, T1, T2 = n2, n1, T2, T1
        if kind == "connect" or not sites:
            pass
        ctype = "point" if kind == "connect" else "pose"
        axes = (0, 1, 2) if (kind == "weld" and not sites and data[10] == 0) else ()
        out.append(Constraint(name=name, type=ctype, a=n1, b=None if n2 == "world" else n2, a_offset=T1,
                              b_offset=T2 if n2 != "world" else T2, axes=axes, origin="mjcf"))
    if skipped:
        _warn(robot, f"{basename}: <equality> not modelled: {', '.join(skipped)}")
    robot.constraints = list(robot.constraints) + out
    if out:
        robot.notes.append(f"{basename}: closed loops from <equality>: " + "; ".join(c.describe() for c in out)
                           + " (exact constraints; MuJoCo's are soft, solref/solimp)")
    return robot
