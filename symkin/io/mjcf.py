"""MJCF (MuJoCo XML) -> :class:`~symkin.io.description.Description`, through MuJoCo's own compiler.

The file is compiled by ``mujoco.MjModel.from_xml_path`` (the optional extra ``symkin[mujoco]``) and
the description is read from the compiled model, so every MJCF rule is MuJoCo's: ``<default>``
classes and ``childclass``, ``pos``/``quat``/``euler``/``axisangle``/``xyaxes``/``zaxis`` frames,
``<compiler angle= eulerseq=>``, ``<include>``, ``<frame>``, ``<replicate>``, ``autolimits``, and the
inertia of bodies without ``<inertial>`` from their geoms (``inertiafromgeom``, meshes included).
What is read (every body's frame relative to its parent, its mass, COM and principal inertia):

* a body is a link named after it (``body<id>`` when unnamed), the world body is the root ``world``;
  a named ``<site>`` is a named frame on its body (a tip if ``--tip`` names it, never a default tip);
* ``hinge`` = revolute, ``slide`` = prismatic, about ``axis`` through the anchor ``pos`` in the body
  frame, measured from ``ref`` (MuJoCo's ``qpos - qpos0``); several joints in one body follow one
  another as MuJoCo applies them; ``ball`` is a spherical joint about its anchor, ``free`` (or
  ``<freejoint/>``) a free-flyer whose configuration is the body's pose in the world (an unnamed one
  is named ``<body>_free``); a body without joints is welded to its parent;
* ``range`` (where limited) gives the limits, ``armature`` the motor inertia (gear ratio 1: MuJoCo adds
  it to the diagonal of M as symkin does, on every dof of a free or ball joint), ``damping`` the
  viscous (every dof of a free or ball joint) and ``frictionloss`` the Coulomb friction (every dof of
  a ball joint); ``stiffness`` (a spring) is not modelled (a warning says so), nor a free joint's
  frictionloss and a ball joint's range (a warning each: :func:`_multi_dof_unmodelled` says why);
  ``<option gravity>`` the gravity;
* the children of a body come in document order: joints are in MuJoCo's dof order.
"""
from __future__ import annotations

import os
import re
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import sympy as sp

from .. import limits
from ..errors import SpecError, SpecWarning
from ..model import Inertial
from ..sympy_helpers import homogeneous, number
from .expr import read_decimal
from .description import Description, JointDesc, LinkDesc
from .mjcf_scan import check_mjcf
from .tree_builder import build

INSTALL = "pip install 'symkin[mujoco]'"
_FORBIDDEN = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)
_TYPES = {0: "free", 1: "ball", 2: "prismatic", 3: "revolute"}     # mjtJoint: FREE, BALL, SLIDE, HINGE


def load_mjcf(path: str, text: str, base: str | None = None, tip=None, lock: dict | None = None,
              drop_below_tip: bool = False, floating_base: bool = False, ignore_constraints: bool = False):
    """The robot an MJCF file describes (see :mod:`symkin.io.tree_builder` for the options), with its
    ``<equality>`` constraints and ``<option>`` flags (:mod:`symkin.io.mjcf_equalities`)."""
    from .mjcf_equalities import read_equalities, read_options
    desc = describe_mjcf(path, text)
    robot = build(desc, base=base, tip=tip, lock=lock, drop_below_tip=drop_below_tip, floating_base=floating_base)
    read_equalities(robot, desc.compiled, _basename(path), ignore=ignore_constraints)   # errors first
    for note in desc.unmodelled:
        robot.notes.append(note)
        warnings.warn(note, SpecWarning)
    return read_options(robot, desc.compiled, _basename(path))


#: MJCF attributes that hold numbers (MuJoCo's schema): checked against urdfdom's grammar before compiling
NUMERIC_ATTRIBUTES = frozenset("""
    pos quat axisangle xyaxes zaxis euler axis range ref springref stiffness damping frictionloss armature
    mass diaginertia fullinertia size fromto density gravity timestep margin gap friction solref solimp
    ctrlrange forcerange actuatorfrcrange gear kp kv springdamper offset count ipos iquat fitscale
    settotalmass boundmass boundinertia polycoef
""".split())
#: direction attributes MuJoCo normalises (squaring their entries): beyond this they overflow to NaN
_DIRECTIONS = {"axis": 3, "zaxis": 3, "xyaxes": 6, "quat": 4, "axisangle": 3}
MAX_DIRECTION = 1e150


def check_numbers(text: str, path: str):
    """Every numeric attribute of the file is ASCII decimal (``0x1``, ``inf``, ``nan``, which MuJoCo's
    ``strtod`` would accept, are refused), and no direction overflows when MuJoCo normalises it
    (``axis="1e200 0 0"``): one :class:`SpecError` naming the element and the attribute. Files it
    ``<include>``s are checked too (found as MuJoCo finds them; a file that cannot be read is left to
    MuJoCo's compiler)."""
    folder = os.path.dirname(os.path.abspath(str(path)))
    todo, seen = [(str(path), text)], set()
    while todo and len(seen) < _MAX_INCLUDES:
        name, body = todo.pop()
        seen.add(os.path.abspath(name))
        root = _check_file(body, name)
        if root is None:
            continue
        for el in root.iter("include"):     # MuJoCo resolves <include file> from the main file's folder
            target = os.path.join(folder, el.get("file") or "")
            if os.path.abspath(target) in seen or not os.path.isfile(target):
                continue                    # MuJoCo's compiler reports a missing file
            try:
                if os.path.getsize(target) > limits.MAX_SPEC_BYTES:
                    continue
                with open(target, encoding="utf-8") as fh:
                    todo.append((target, fh.read()))
            except (OSError, UnicodeDecodeError):
                continue


_MAX_INCLUDES = 100


def _check_file(text: str, path: str):
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return None                 # MuJoCo's compiler says what is malformed, with the line
    for el in root.iter():
        if not isinstance(el.tag, str) or el.tag == "flag":     # <flag gravity="disable">: keywords, not numbers
            continue
        for attr, value in el.attrib.items():
            if attr not in NUMERIC_ATTRIBUTES:
                continue
            name = el.get("name")
            what = f"{_basename(path)}: <{el.tag}{f' name={name!r}' if name else ''}> {attr}"
            values = [read_decimal(tok, what) for tok in re.split(r"[ \t\n\r]+", value.strip(" \t\n\r"))
                      if tok]
            k = _DIRECTIONS.get(attr)
            if k is not None and any(abs(x) > MAX_DIRECTION for x in values[:k]):
                raise SpecError(f"{what}={value!r}: a direction with entries beyond {MAX_DIRECTION:g} overflows "
                                f"when MuJoCo normalises it; give it at a moderate length (a unit vector)")
    return root


def compile_mjcf(path: str, text: str):
    """``mujoco.MjModel`` of the file; one :class:`SpecError` line for every problem."""
    if _FORBIDDEN.search(text):
        raise SpecError(f"{path}: DOCTYPE and ENTITY declarations are not accepted")
    check_numbers(text, path)
    check_mjcf(path, text)                 # includes and body counts, before the compiler runs
    try:
        import mujoco
    except ImportError:
        raise SpecError(f"{path}: reading MJCF files needs the mujoco package: {INSTALL}") from None
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:          # MuJoCo's compiler raises ValueError with its own message
        msg = " ".join(str(exc).split())
        raise SpecError(f"{path}: MuJoCo cannot compile it: {msg}") from None


def describe_mjcf(path: str, text: str) -> Description:
    """The :class:`~symkin.io.description.Description` of an MJCF file, from MuJoCo's compiled model."""
    m = compile_mjcf(path, text)
    bodies = [_name(m.body(b).name, f"body{b}") for b in range(m.nbody)]
    bodies[0] = "world"
    if len(set(bodies)) != len(bodies):
        raise SpecError(f"{path}: two bodies share a name")
    links = {name: LinkDesc(name) for name in bodies}
    joints = {}
    springs, multi = [], []
    for b in range(1, m.nbody):
        body = bodies[b]
        links[body].inertial = _inertial(m, b)
        parent = bodies[m.body_parentid[b]]
        T = _pose(m.body_pos[b], m.body_quat[b])
        adr, count = int(m.body_jntadr[b]), int(m.body_jntnum[b])
        if count == 0:
            joints[f"{body}_weld"] = JointDesc(name=f"{body}_weld", type="fixed", parent=parent, child=body,
                                               origin=T)
            continue
        for k, j in enumerate(range(adr, adr + count)):
            unnamed = not m.joint(j).name
            name = _name(m.joint(j).name, f"{body}_{_TYPES[int(m.jnt_type[j])]}" if _TYPES[int(m.jnt_type[j])]
                         in ("free", "ball") else f"joint{j}")
            child = body if k == count - 1 else f"{body}/{name}"
            if child != body:
                links[child] = LinkDesc(child, frame=False, leaf_tip=False)
            joints[name] = _joint(m, j, name, parent, child, T if k == 0 else sp.eye(4))
            joints[name].table["unnamed"] = unnamed
            if m.jnt_stiffness[j] != 0:
                springs.append(name)
            if joints[name].type in ("free", "ball"):
                multi.append((j, name))
            parent = child
    for s in range(m.nsite):
        name = m.site(s).name
        if not name:
            continue
        if name in links:
            name = f"{name}_site"
            if name in links:
                continue
        links[name] = LinkDesc(name, frame=True, leaf_tip=False)
        joints[f"{name}_weld"] = JointDesc(name=f"{name}_weld", type="fixed", parent=bodies[m.site_bodyid[s]],
                                           child=name, origin=_pose(m.site_pos[s], m.site_quat[s]))
    desc = Description(name=_model_name(text), links=links, joints=joints, origin=str(path), source=text,
                       format="mjcf", gravity=sp.Matrix([number(float(x)) for x in m.opt.gravity]))
    desc.compiled = m          # the MjModel (equalities and options: symkin.io.mjcf_equalities)
    # what the tree leaves out: a warning and a robot.notes entry each (load_mjcf)
    desc.unmodelled = [f"{_basename(path)}: the joint stiffness (springs) of {', '.join(springs)} is not modelled"] \
        if springs else []
    desc.unmodelled += _multi_dof_unmodelled(m, multi, _basename(path))
    return desc


def _multi_dof_unmodelled(m, joints, where) -> list:
    """The notes for what MuJoCo gives a free or ball joint and symkin does not model: a free joint's
    ``frictionloss`` (MuJoCo's dry friction acts on each component of its ``qvel = [v_world; w_body]``,
    a Coulomb term on each of symkin's ``v = [v_body; w_body]``: on the translation they differ as soon
    as the body turns) and a ball joint's ``range`` (MuJoCo's limit on the rotation angle).

    Their ``armature`` (the kinetic energy ``a |qvel|^2 / 2 = a |v|^2 / 2``: ``a`` on the diagonal of ``M``
    and, in symkin's body-frame ``v``, ``a (w x v_body)`` in ``h``, :func:`symkin.dynamics.friction.armature_coriolis`)
    and ``damping`` (``-b qvel``, i.e. ``-b v``: ``P^T P = I``), and a ball joint's ``frictionloss`` (its
    ``qvel`` is symkin's ``w``), are modelled."""
    physics, ranges = [], []
    for j, name in joints:
        dofs = slice(int(m.jnt_dofadr[j]), int(m.jnt_dofadr[j]) + 6)
        if int(m.jnt_type[j]) == 0 and np.any(m.dof_frictionloss[dofs] != 0):
            physics.append(f"{name} (frictionloss {_fmt_values(m.dof_frictionloss[dofs])})")
        if m.jnt_limited[j] and int(m.jnt_type[j]) == 1:
            ranges.append(f"{name} (range {float(m.jnt_range[j][1]):g} rad)")
    out = []
    if physics:
        out.append(f"{where}: the frictionloss of free joints is not modelled (MuJoCo's acts on each component of "
                   f"the world-frame linear velocity, symkin's Coulomb friction on each of the body-frame one; "
                   f"their armature and damping are modelled): {'; '.join(physics)}")
    if ranges:
        out.append(f"{where}: the range of ball joints (MuJoCo's limit on the rotation angle) is not modelled: "
                   f"multi-DoF joints have no limits (docs/conventions.md): {'; '.join(ranges)}")
    return out


def _fmt_values(x) -> str:
    values = sorted({float(v) for v in x})
    return f"{values[0]:g}" if len(values) == 1 else "/".join(f"{float(v):g}" for v in x)


def _joint(m, j, name, parent, child, T_parent_body) -> JointDesc:
    kind = _TYPES[int(m.jnt_type[j])]
    p = [float(x) for x in m.jnt_pos[j]]
    anchor, back = _translation(p), _translation([-x for x in p])
    jd = JointDesc(name=name, type=kind, parent=parent, child=child, origin=T_parent_body * anchor, post=back,
                   table={"xyz": [number(x) for x in p], "mjcf_type": {"revolute": "hinge", "prismatic": "slide"}
                          .get(kind, kind)})
    dof = int(m.jnt_dofadr[j])        # MJCF gives armature, damping, frictionloss per joint: equal on its dofs
    jd.armature = number(float(m.dof_armature[dof]))
    jd.viscous = number(float(m.dof_damping[dof]))
    if kind == "free":       # qpos is the body's pose in the world (its pos/quat are only qpos0)
        jd.table["reference"] = jd.origin * jd.post          # where it is locked off the chains: qpos0
        jd.origin, jd.post = sp.eye(4), sp.eye(4)
        return jd            # its frictionloss is not modelled (_multi_dof_unmodelled says why)
    jd.coulomb = number(float(m.dof_frictionloss[dof]))
    if kind == "ball":
        return jd
    axis = np.asarray(m.jnt_axis[j], dtype=float)
    if not np.all(np.isfinite(axis)) or not np.linalg.norm(axis) > 0:   # e.g. from an <include>d file
        raise SpecError(f"joint {name!r}: MuJoCo compiled its axis to {[float(x) for x in axis]}; give a finite, non-zero axis "
                        f"of moderate length")
    jd.axis = sp.Matrix([number(float(x)) for x in axis / np.linalg.norm(axis)])
    jd.table["axis"] = list(jd.axis)
    jd.table["urdf_type"] = jd.table["mjcf_type"]
    ref = float(m.qpos0[m.jnt_qposadr[j]])
    if ref != 0:      # MuJoCo moves the joint by qpos - ref: exp(-[S] ref) joins the origin
        R = _rotation_about(axis, -ref) if kind == "revolute" else None
        jd.origin = jd.origin * (homogeneous(R, [0, 0, 0]) if R is not None
                                 else _translation(list(-ref * axis / np.linalg.norm(axis))))
    if m.jnt_limited[j]:
        jd.lower, jd.upper = (float(x) for x in m.jnt_range[j])
    return jd


def _inertial(m, b) -> Inertial:
    R = _quat_matrix(m.body_iquat[b])
    I = R @ np.diag(m.body_inertia[b]) @ R.T
    I = (I + I.T) / 2
    return Inertial(number(float(m.body_mass[b])), sp.Matrix([number(float(x)) for x in m.body_ipos[b]]),
                    sp.Matrix(3, 3, [number(float(x)) for x in I.ravel()]))


def _quat_matrix(q) -> np.ndarray:
    w, x, y, z = (float(v) for v in q / np.linalg.norm(q))
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _rotation_about(axis, angle) -> np.ndarray:
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _pose(pos, quat) -> sp.Matrix:
    return homogeneous(_quat_matrix(quat), pos)


def _translation(p) -> sp.Matrix:
    return homogeneous(np.eye(3), p)


def _name(name: str, fallback: str) -> str:
    return name if name else fallback


def _model_name(text: str) -> str:
    try:
        return ET.fromstring(text).get("model") or ""
    except ET.ParseError:
        return ""


def _basename(path) -> str:
    return re.split(r"[\\/]", str(path))[-1]
