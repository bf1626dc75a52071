"""A :class:`~symkin.io.description.Description` -> :class:`~symkin.robot.Robot`: the whole robot the
file describes, as Pinocchio's ``buildModelFromUrdf`` followed by ``buildReducedModel`` for the locks.

* The world frame is the ``base`` link's frame (default: the single root). Everything below ``base``
  belongs to the model; what is above it, and its fixed base, carries no dynamics.
* ``tips`` name the tool frames (default: every leaf below ``base`` reached through a moving joint).
  The *modelled chains* are the paths from ``base`` to the tips; their joints are coordinates.
* Every other moving joint is **locked**: at ``lock[name]`` or 0 clipped into its limits, its motion at
  that value folded into a constant; its bodies then belong to the nearest modelled link above
  (``buildReducedModel``). Joints of several DoF (floating, planar, ball, free) are an error on a
  modelled chain and locked at their neutral (identity) off it.
* A mimic joint (``q = multiplier q_master + offset``; a mimic of a mimic composes, a cycle is an
  error) follows its master: it is modelled (``Joint.mimic``, not a coordinate) when its master is a
  coordinate, locked at ``multiplier value + offset`` when its master is locked. A mimic joint on a
  modelled chain makes its master a coordinate. ``lock`` on a master locks its mimic joints with it;
  ``lock`` on a mimic joint is an error (lock its master).
* ``drop_below_tip``: what hangs below a tip (and is on no chain to another tip) is left out of the
  model, bodies and joints: the bare-flange arm.
* Joints come in depth-first order over ``children`` (Pinocchio's order for URDF, MuJoCo's for MJCF);
  every link (MJCF: body and site) in the model is a named frame (``robot.links``).
* A link with mass 0 and an inertia keeps its inertia (as Pinocchio does; a note names it). An inertia
  that is not physical (not positive semi-definite relative to its scale) is judged on the rigid body
  the link belongs to (the links fixed together, whose combined inertia is what the dynamics use): an
  error when that body moves with the model and its combined inertia is not physical, a note when it
  is (example-robot-data's TIAGo antennas, 1e-6 kg, fixed to a floating base) and a note on a body that
  cannot affect the modelled dynamics: fixed to the base, above ``base``, below a tip left out.
"""
from __future__ import annotations

from ..floating import float_base

import math
import re

import sympy as sp

from .. import lie, limits
from ..engines import SYMPY
from ..errors import SpecError
from ..model import Convention, Joint, JointType, Link, Mimic
from ..names import check_model_names, sanitize_robot_name
from ..physical import check_inertia_values, check_physical
from ..suggest import did_you_mean
from ..sympy_helpers import number
from .description import MULTI_DOF, Description, JointDesc, some
from .spec import combine_inertials

_TYPES = {"revolute": JointType.REVOLUTE, "continuous": JointType.REVOLUTE, "prismatic": JointType.PRISMATIC,
          "floating": JointType.FREE, "free": JointType.FREE, "ball": JointType.SPHERICAL,
          "planar": JointType.PLANAR}


def parse_tips(tip) -> list[str] | None:
    """``"a,b"`` / ``["a", "b"]`` / ``None`` -> a list of names (None: the default)."""
    if tip is None:
        return None
    items = [t.strip() for t in tip.split(",")] if isinstance(tip, str) else [str(t).strip() for t in tip]
    items = [t for t in items if t]
    if not items:
        raise SpecError("--tip: give one or more link names, comma-separated")
    return list(dict.fromkeys(items))


def sanitize_name(name: str | None, fallback: str = "robot") -> str:
    """A robot name every backend accepts (:func:`symkin.names.sanitize_robot_name`: ``"2dof planar"``
    -> ``"robot_2dof_planar"``)."""
    return sanitize_robot_name(name, fallback)


def build(desc: Description, base: str | None = None, tip=None, lock: dict | None = None,
          drop_below_tip: bool = False, floating_base: bool = False):
    """The :class:`~symkin.robot.Robot` of ``desc`` (see the module docstring); ``floating_base``
    puts the ``base`` link on a free-flyer joint (its inertial then counts)."""
    from ..robot import Robot
    origin = desc.origin
    kind = "body" if desc.format == "mjcf" else "link"
    tips = parse_tips(tip)
    for role, name in [("base", base)] + [("tip", t) for t in tips or []]:
        if name is not None and name not in desc.links:
            raise SpecError(f"{origin}: --{role} {name!r} is not a {kind} of the description"
                            f"{did_you_mean(name, desc.links)} ({kind}s: {some(desc.links)})")
    if base is None:
        if len(desc.roots) > 1:
            raise SpecError(f"{origin}: several root links ({some(desc.roots)}); pick one with --base")
        base = desc.roots[0]
    below = desc.subtree(base)
    below_set = set(below)
    if tips is None:
        tips = [n for n in below if desc.links[n].leaf_tip
                and not any(desc.links[c].leaf_tip for c in desc.subtree(n)[1:])
                and any(desc.joints[j].moving for j in desc.path(base, n))]
        if not tips and floating_base:        # one rigid body on a free-flyer (a quadrotor): its frame is the tip
            tips = [base]
        if not tips:
            raise SpecError(f"{origin}: no revolute, continuous or prismatic joint below {base!r}")
    paths = {}
    for t in tips:
        if t not in below_set or (t == base and not floating_base):
            raise SpecError(f"{origin}: --tip {t!r} is not below --base {base!r}")
        paths[t] = desc.path(base, t)

    # what belongs to the model -----------------------------------------------------
    chain_order = list(dict.fromkeys(j for p in paths.values() for j in p))   # base to tip, tip by tip
    on_chain = set(chain_order)
    scope = below_set
    dropped = set()
    if drop_below_tip:
        keep = {desc.joints[j].child for j in on_chain} | {base} | set(tips)
        for t in tips:
            dropped |= {n for n in desc.subtree(t) if n not in keep}
        scope = below_set - dropped
    in_scope = [j for n in below if n in scope for j in desc.children[n] if desc.joints[j].child in scope]
    lock = _check_locks(desc, lock or {}, set(in_scope), origin)
    masters = {j: _resolve_mimic(desc, j) for j in in_scope
               if desc.joints[j].mimic is not None and desc.joints[j].one_dof}

    coordinates = set()
    for j in chain_order:             # in order: the error names the joint nearest the base, every run
        jd = desc.joints[j]
        if jd.type in MULTI_DOF and jd.type in ("free", "floating") and floating_base:
            raise SpecError(f"{_describe(jd)}: the description already floats below --base {base!r}; "
                            f"leave out --floating-base, or pass --base {jd.child!r} to float that body")
        if not jd.moving:
            continue
        root = masters[j][0] if j in masters else j
        if root not in lock and (root in set(in_scope) or root == j):
            coordinates.add(root)
    modelled = set(coordinates) | {j for j, (root, _, _) in masters.items() if root in coordinates}
    # every modelled joint becomes one Joint of the walk below: refuse too many before any transform or
    # inertial is combined (a 300-joint refusal then costs no SymPy arithmetic)
    limits.check_joint_count(len(modelled), f"{_basename(origin)}: the model")

    values = {}          # locked 1-DoF joint -> value
    notes = []
    for j in in_scope:
        jd = desc.joints[j]
        if not jd.one_dof or j in modelled:
            continue
        if j in masters:
            root, mult, off = masters[j]
            values[j] = mult * _lock_value(desc.joints[root], lock) + off
        else:
            values[j] = _lock_value(jd, lock)
    locked_user = [j for j in values if j in lock]
    locked_default = [j for j in values if j not in lock and j not in masters]
    locked_mimic = [j for j in values if j in masters]
    if locked_default:
        notes.append("locked at 0 (clipped into the limits), off the chains to the tips: "
                     + ", ".join(f"{j} = {_fmt(values[j])}" for j in locked_default))
    if locked_user:
        notes.append("locked by --lock: " + ", ".join(f"{j} = {_fmt(values[j])}" for j in locked_user))
    if locked_mimic:
        notes.append("mimic joints locked with their master: "
                     + ", ".join(f"{j} = {_fmt(values[j])}" for j in locked_mimic))
    neutral = [j for j in in_scope if desc.joints[j].type in MULTI_DOF and j not in modelled]
    if neutral:
        notes.append("joints of several DoF off the chains, locked at their neutral: " + ", ".join(neutral))
    if drop_below_tip and dropped:
        notes.append(f"--drop-below-tip: the {len(dropped)} link(s) below the tips are left out "
                     f"(tool frame at the bare {'flange' if len(tips) == 1 else 'tips'})")

    # the depth-first walk -------------------------------------------------------------
    joints: list[Joint] = []
    index = {}                                   # modelled joint name -> index
    links = [Link(base, -1, sp.eye(4))] if desc.links[base].frame else []
    where = {base: (-1, sp.eye(4))}              # link -> (body index, T_body_link)
    massless, moving = [], set()                  # links with mass 0 and an inertia; links that move
    base_inertial = desc.links[base].inertial     # the floating body's, with what is fixed to it
    unphysical = {}                               # body (-1: the floating base) -> its links not physical alone
    if floating_base:
        if desc.links[base].problem is not None:
            unphysical[-1] = [base]
        moving.add(base)
    for n in below:
        if n not in scope or n == base:
            continue
        j = desc.parent_joint[n]
        jd = desc.joints[j]
        body, T = where[jd.parent]
        if j in modelled:
            if jd.type in ("free", "floating") and body >= 0:
                raise SpecError(f"{_describe(jd)}: a free joint below a moving joint is not supported; "
                                f"pass --base {jd.child!r} to model what hangs from it")
            joints.append(_joint(jd, T, body))
            index[j] = len(joints) - 1
            where[n] = (index[j], sp.eye(4))
        else:
            motion = jd.table.get("reference", sp.eye(4)) if j not in values else \
                lie.exp_twist(_twist(jd), number(values[j]), SYMPY)
            where[n] = (body, T * jd.origin * motion * jd.post)
        body, T = where[n]
        ld = desc.links[n]
        if ld.frame:
            links.append(Link(n, body, T))
        if body >= 0 and not _is_zero(ld.inertial):
            if ld.problem is not None:
                unphysical.setdefault(body, []).append(n)
            joints[body].link = combine_inertials(joints[body].link, ld.inertial, T)
            if ld.inertial.mass == 0:
                massless.append(n)
            moving.add(n)
        elif body < 0 and floating_base and not _is_zero(ld.inertial):   # fixed to a floating base: counts
            if ld.problem is not None:
                unphysical.setdefault(-1, []).append(n)
            base_inertial = combine_inertials(base_inertial, ld.inertial, T)
            moving.add(n)
    # a link's own inertia that is not physical counts through its rigid body (the links fixed together, as the
    # dynamics and Pinocchio see them): an error when that body is not physical, else a note naming the link
    kept = []
    for body, names in unphysical.items():
        composite = base_inertial if body < 0 else joints[body].link
        try:
            check_inertia_values(composite.inertia, "")
        except SpecError:
            raise SpecError(desc.links[names[0]].problem) from None
        kept += names
    if kept:
        notes.append("inertias that are not physical alone, on bodies whose combined inertia (with the links "
                     "fixed to them, what the dynamics use) is physical: "
                     + "; ".join(_problem(desc.links[n].problem) for n in kept))
    if massless:
        notes.append("massless links with an inertia (mass 0; the inertia is kept, as Pinocchio does): "
                     + ", ".join(massless))
    ignored = [n for n, ld in desc.links.items() if ld.problem is not None and n not in moving]
    if ignored:
        notes.append("inertias that are not physical, on bodies that cannot affect the modelled dynamics "
                     "(fixed to the base or outside the model), ignored: "
                     + "; ".join(_problem(desc.links[n].problem) for n in ignored))
    for j, i in index.items():
        if j in masters:
            root, mult, off = masters[j]
            joints[i].mimic = Mimic(index[root], number(mult), number(off))
    if not floating_base and not any(j.mimic is None for j in joints):
        what = f"{base!r} and {tips[0]!r}" if len(tips) == 1 else f"{base!r} and the tips"
        raise SpecError(f"{origin}: no revolute, continuous or prismatic joint left between {what}")

    name = sanitize_name(desc.name, fallback=_stem(origin))
    options = f"base={base} tips={','.join(tips)} lock={sorted(lock.items())} drop_below_tip={bool(drop_below_tip)}"
    tool = next(lk.offset for lk in links if lk.name == tips[0]) if len(tips) == 1 else sp.eye(4)
    kw = {} if desc.gravity is None else {"gravity": desc.gravity}
    limits.check_joint_count(len(joints), f"{_basename(origin)}: the model")
    check_model_names([(f"joint {j.name!r}", j.name) for j in joints], where=_basename(origin))
    robot = Robot(name=name, convention=Convention.MJCF if desc.format == "mjcf" else Convention.URDF,
                  joints=joints, tool=tool, links=links, tips=list(tips), notes=desc.notes + notes,
                  source=f"{desc.source}\n<!-- symkin model: {options} -->\n", base_link=base,
                  tip_link=tips[0] if len(tips) == 1 else None, locked={j: float(v) for j, v in values.items()},
                  **kw)
    if floating_base:
        robot = float_base(robot, base_inertial)
    return check_physical(robot)


def _describe(jd: JointDesc) -> str:
    """``joint 'x'``, or for MuJoCo's unnamed free joint ``free joint of body 'pelvis'``."""
    if jd.table.get("unnamed"):
        return f"{jd.table.get('mjcf_type', jd.type)} joint of body {jd.child!r}"
    return f"joint {jd.name!r}"


# ----------------------------------------------------------------------------------------


def _twist(jd: JointDesc) -> sp.Matrix:
    z = sp.zeros(3, 1)
    return sp.Matrix.vstack(jd.axis, z) if jd.type == "prismatic" else sp.Matrix.vstack(z, jd.axis)


def _joint(jd: JointDesc, T_parent, parent: int) -> Joint:
    if jd.type in MULTI_DOF:
        return Joint(name=jd.name, type=_TYPES[jd.type], twist=sp.zeros(6, 1), pre=T_parent * jd.origin,
                     post=jd.post, link_name=jd.child, motor_inertia=jd.armature, viscous=jd.viscous,
                     coulomb=jd.coulomb, parent=parent, table=dict(jd.table))
    return Joint(name=jd.name, type=_TYPES[jd.type], twist=_twist(jd), pre=T_parent * jd.origin,
                 post=jd.post, lower=jd.lower, upper=jd.upper, velocity_limit=jd.velocity_limit,
                 effort_limit=jd.effort_limit, link_name=jd.child, motor_inertia=jd.armature,
                 viscous=jd.viscous, coulomb=jd.coulomb, parent=parent, table=dict(jd.table))


def _check_locks(desc: Description, lock: dict, in_scope: set, origin: str) -> dict:
    """``--lock NAME=VALUE`` items checked: a 1-DoF joint of the model (or the master of one), not a
    mimic joint, a finite value within its limits."""
    out = {}
    mastered = {desc.joints[j].mimic.master for j in in_scope if desc.joints[j].mimic is not None}
    for name, value in lock.items():
        jd = desc.joints.get(name)
        if jd is None:
            raise SpecError(f"--lock {name}: no joint {name!r} in {_basename(origin)}{did_you_mean(name, desc.joints)} "
                            f"(joints: {some(desc.joints)})")
        if name not in in_scope and name not in mastered:
            raise SpecError(f"--lock {name}: joint {name!r} is not part of the model (it is above --base or "
                            f"below a tip left out)")
        if not jd.one_dof:
            raise SpecError(f"--lock {name}: joint {name!r} is {jd.type}; only revolute, continuous and prismatic "
                            f"joints are locked at a value")
        if jd.mimic is not None:
            raise SpecError(f"--lock {name}: joint {name!r} mimics {jd.mimic.master!r}; lock "
                            f"{jd.mimic.master!r} instead (its mimic joints follow it)")
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise SpecError(f"--lock {name}: {value!r} is not a number") from None
        if not math.isfinite(v):
            raise SpecError(f"--lock {name}: the value must be finite")
        lo, hi = jd.lower, jd.upper
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise SpecError(f"--lock {name}={v:g}: outside the joint's limits [{_fmt(lo)}, {_fmt(hi)}]")
        out[name] = v
    return out


def _lock_value(jd: JointDesc, lock: dict) -> float:
    if jd.name in lock:
        return lock[jd.name]
    v = 0.0
    if jd.lower is not None:
        v = max(v, jd.lower)
    if jd.upper is not None:
        v = min(v, jd.upper)
    return v


def _resolve_mimic(desc: Description, name: str):
    """``(root master, multiplier, offset)`` of a mimic joint, composing mimics of mimics."""
    mult, off, seen, j = 1.0, 0.0, [name], name
    while desc.joints[j].mimic is not None and desc.joints[j].one_dof:
        m = desc.joints[j].mimic
        master = desc.joints.get(m.master)
        if master is None:
            raise SpecError(f"joint {j!r}: <mimic joint={m.master!r}>: no such joint")
        if not master.one_dof:
            raise SpecError(f"joint {j!r}: <mimic joint={m.master!r}>: the master is {master.type}, "
                            f"not a revolute, continuous or prismatic joint")
        mult, off = mult * m.multiplier, mult * m.offset + off
        if m.master in seen:
            raise SpecError(f"joint {name!r}: mimic joints form a cycle: {' -> '.join(seen + [m.master])}")
        seen.append(m.master)
        j = m.master
    return j, mult, off


def _is_zero(inertial) -> bool:
    return inertial.mass == 0 and all(x == 0 for x in inertial.inertia)


def _problem(message: str) -> str:
    """``link 'a' <inertial> <inertia>: the inertia matrix is ...`` -> ``link 'a': the inertia matrix is ...``"""
    head, _, rest = message.partition(": ")
    return f"{head.split(' <')[0]}: {rest}" if rest else message


def _fmt(x) -> str:
    if x is None:
        return "none"
    return f"{float(x):.6g}"


def _basename(origin):
    return re.split(r"[\\/]", origin)[-1]


def _stem(origin):
    s = _basename(origin)
    return s.rsplit(".", 1)[0] if "." in s else s
