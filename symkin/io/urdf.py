"""URDF -> :class:`~symkin.io.description.Description` -> :class:`~symkin.robot.Robot` (the whole robot).

The text is read into a description first (links with their ``<inertial>``, joints with parent,
child, ``<origin>``, ``<axis>`` (default ``1 0 0``), type, ``<limit>``, ``<dynamics damping friction>``
and ``<mimic joint multiplier offset>``); :func:`symkin.io.tree_builder.build` then models it as
Pinocchio's ``buildModelFromUrdf`` does, reduced by the locks as ``buildReducedModel``: see that
module for what a tip, a lock and ``drop_below_tip`` are. URDF link frames are symkin's link frames
(a joint's ``pre`` is its origin, ``post`` the identity); ``continuous`` is a revolute joint without
position limits; an inertial's ``origin xyz/rpy`` is converted into its link frame.

The text is parsed by :mod:`xml.etree.ElementTree` after refusing DOCTYPE and entity
declarations (no entity expansion, no "billion laughs"); every problem is a
:class:`~symkin.errors.SpecError` naming the element (``joint 'j3': ...``).
"""
from __future__ import annotations

import math
import re
import warnings
import xml.etree.ElementTree as ET

import sympy as sp

from .. import limits
from ..model import Inertial
from ..robot import Robot
from .description import ONE_DOF, Description, JointDesc, LinkDesc, Mimic, some
from .expr import SpecError, number, read_decimal
from .small_matrices import xyz_rpy_numbers
from .spec import SpecWarning, check_inertia
from .tree_builder import build, sanitize_name  # noqa: F401  (sanitize_name: symkin.io.urdf.sanitize_name)

KNOWN_TYPES = set(ONE_DOF) | {"fixed", "floating", "planar"}
_FORBIDDEN = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)


# ----------------------------------------------------------------------------
# small parsers


def _floats(text, count, where, attr):
    if text is None:
        return None
    parts = [p for p in re.split(r"[ \t\n\r]+", text) if p]     # XML whitespace (urdfdom splits on spaces)
    if len(parts) != count:
        raise SpecError(f"{where}: {attr}={text!r}: expected {count} numbers")
    return [_float(p, where, attr) for p in parts]


def _float(text, where, attr):
    return read_decimal(text, f"{where}: {attr}")


def _origin(elem, where):
    """``<origin xyz rpy>`` of ``elem`` -> (4x4 SymPy, xyz list, rpy list)."""
    o = elem.find("origin")
    xyz, rpy = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    if o is not None:
        xyz = _floats(o.get("xyz"), 3, f"{where} <origin>", "xyz") or xyz
        rpy = _floats(o.get("rpy"), 3, f"{where} <origin>", "rpy") or rpy
    xyz_s, rpy_s = [number(x) for x in xyz], [number(x) for x in rpy]
    return xyz_rpy_numbers(xyz_s, rpy_s), xyz_s, rpy_s


def _axis(elem, where):
    a = elem.find("axis")
    values = [1.0, 0.0, 0.0]
    if a is not None and a.get("xyz") is not None:
        values = _floats(a.get("xyz"), 3, f"{where} <axis>", "xyz")
    big = max(abs(x) for x in values)
    norm = big * math.sqrt(sum((x / big) ** 2 for x in values)) if big > 0 else 0.0   # no overflow at 1e200
    if norm < 1e-12:
        raise SpecError(f"{where} <axis>: zero axis")
    ax = sp.Matrix([number(x) for x in values])
    if abs(norm - 1) > 1e-9:
        warnings.warn(f"{where} <axis>: axis {values} is not unit length; normalised", SpecWarning)
    if norm != 1.0:
        if all(isinstance(x, sp.Integer) for x in ax):
            ax = ax / sp.sqrt(sum(x ** 2 for x in ax))
        else:
            ax = ax / sp.Float(norm)
    return ax


def _inertial(link_elem, where):
    """The link's ``<inertial>`` in the link frame (zero when there is none), and why its inertia is not
    physical (None when it is)."""
    el = link_elem.find("inertial")
    if el is None:
        return Inertial.zero(), None
    where = f"{where} <inertial>"
    T, _, _ = _origin(el, where)
    # an <inertial> needs <mass value> (as in urdfdom, the parser of ROS and Pinocchio, which refuses the
    # file otherwise); a missing <inertia> or attribute reads as 0 (urdfdom would refuse those too)
    m = el.find("mass")
    if m is None or m.get("value") is None:
        raise SpecError(f"{where}: missing <mass value=...> (an <inertial> needs one, as in urdfdom)")
    mass = _float(m.get("value"), f"{where} <mass>", "value")
    if mass < 0:
        raise SpecError(f"{where} <mass>: negative mass {mass}")
    ie = el.find("inertia")
    vals = {}
    for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
        if ie is None or ie.get(k) is None:
            vals[k] = 0.0
            continue
        vals[k] = _float(ie.get(k), f"{where} <inertia>", k)
    I = sp.Matrix([[vals["ixx"], vals["ixy"], vals["ixz"]],
                   [vals["ixy"], vals["iyy"], vals["iyz"]],
                   [vals["ixz"], vals["iyz"], vals["izz"]]]).applyfunc(number)
    try:
        check_inertia(I, f"{where} <inertia>")
        problem = None
    except SpecError as exc:            # decided by the builder: an error if the body moves with the model
        problem = str(exc)
    R = T[0:3, 0:3]
    if R != sp.eye(3):
        I = R * I * R.T
        I = (I + I.T) / 2
    return Inertial(number(mass), T[0:3, 3:4], I), problem


# ----------------------------------------------------------------------------
# the description


def parse_xml(text: str, origin: str = "<urdf>"):
    """The ``<robot>`` element of a URDF text; refuses DOCTYPE/ENTITY declarations."""
    if _FORBIDDEN.search(text):
        raise SpecError(f"{origin}: DOCTYPE and ENTITY declarations are not accepted in a URDF")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line, col = getattr(exc, "position", (None, None))
        where = f" at line {line}, column {col + 1}" if line is not None else ""
        msg = str(exc).split(":")[0]
        raise SpecError(f"{origin}: malformed XML{where}: {msg}") from None
    # a default namespace (<robot xmlns="...">) prefixes every tag with "{uri}": drop it
    for el in root.iter():
        if isinstance(el.tag, str) and el.tag.startswith("{"):
            el.tag = el.tag.split("}", 1)[1]
    if root.tag != "robot":
        raise SpecError(f"{origin}: the root element is <{root.tag}>, not <robot>")
    return root


def describe_urdf(text: str, origin: str = "<urdf>") -> Description:
    """The :class:`~symkin.io.description.Description` of a URDF text."""
    root = parse_xml(text, origin)
    elements = root.findall("link")
    if len(elements) > limits.MAX_LINKS:      # counted before any inertial is read: a refusal costs no parsing
        raise SpecError(f"the URDF has {len(elements)} links; symkin reads at most {limits.MAX_LINKS}")
    links = {}
    for el in elements:
        name = el.get("name")
        if not name:
            raise SpecError("<link> without a name")
        if name in links:
            raise SpecError(f"link {name!r}: defined twice")
        inertial, problem = _inertial(el, f"link {name!r}")
        links[name] = LinkDesc(name, inertial, problem=problem)
    if not links:
        raise SpecError("the URDF has no <link>")
    joints = {}
    for el in root.findall("joint"):
        jd = _joint(el, links)
        if jd.name in joints:
            raise SpecError(f"joint {jd.name!r}: defined twice")
        joints[jd.name] = jd
    return Description(name=root.get("name"), links=links, joints=joints, origin=origin, source=text,
                       format="urdf")


def _joint(el, links) -> JointDesc:
    name = el.get("name")
    if not name:
        raise SpecError("<joint> without a name")
    where = f"joint {name!r}"
    jtype = el.get("type")
    if jtype is None:
        raise SpecError(f"{where}: missing type")
    if jtype not in KNOWN_TYPES:
        raise SpecError(f"{where}: unknown joint type {jtype!r} "
                        f"(URDF types: {', '.join(sorted(KNOWN_TYPES))})")
    ends = []
    for tag in ("parent", "child"):
        e = el.find(tag)
        if e is None or not e.get("link"):
            raise SpecError(f"{where}: missing <{tag} link=...>")
        if e.get("link") not in links:
            raise SpecError(f"{where}: <{tag}> link {e.get('link')!r} is not defined "
                            f"(links: {some(links)})")
        ends.append(e.get("link"))
    T, xyz, rpy = _origin(el, where)
    jd = JointDesc(name=name, type=jtype, parent=ends[0], child=ends[1], origin=T,
                   table={"xyz": xyz, "rpy": rpy, "urdf_type": jtype})
    if jtype == "planar":
        _planar_axis(el, where)
    if jtype in ONE_DOF:
        jd.axis = _axis(el, where)
        jd.table["axis"] = list(jd.axis)
        _limits(jd, el, jtype, where)
        _dynamics(jd, el, where)
        m = el.find("mimic")
        if m is not None:
            if not m.get("joint"):
                raise SpecError(f"{where} <mimic>: missing joint=...")
            w = f"{where} <mimic>"
            mult = 1.0 if m.get("multiplier") is None else _float(m.get("multiplier"), w, "multiplier")
            off = 0.0 if m.get("offset") is None else _float(m.get("offset"), w, "offset")
            jd.mimic = Mimic(m.get("joint"), mult, off)
    return jd


def _planar_axis(el, where):
    """A planar joint moves in the x-y plane of its frame (Pinocchio's ``JointModelPlanar``); an ``<axis>``
    (the URDF plane's normal) other than ``0 0 1`` would put the plane elsewhere: an error, not ignored."""
    a = el.find("axis")
    if a is None or a.get("xyz") is None:
        return
    values = _floats(a.get("xyz"), 3, f"{where} <axis>", "xyz")
    big = max(abs(x) for x in values)
    if not (big > 0 and values[2] > 0 and abs(values[0]) <= 1e-9 * big and abs(values[1]) <= 1e-9 * big):
        raise SpecError(f"{where} <axis>: a planar joint with the normal {values} is not modelled: symkin's planar "
                        f"joint moves in the x-y plane of its frame (normal 0 0 1, as Pinocchio's JointModelPlanar); "
                        f"turn the joint's <origin> so that the plane's normal is its z axis")


def load_urdf_text(text: str, origin: str = "<urdf>", base: str | None = None, tip=None,
                   lock: dict | None = None, drop_below_tip: bool = False, floating_base: bool = False) -> Robot:
    """The robot a URDF text describes (see :mod:`symkin.io.tree_builder` for base, tip, lock,
    drop_below_tip and floating_base; ``tip`` is a link name, a comma-separated list or a list).
    ``floating`` joints are free-flyers, ``planar`` joints move in the x-y plane of their frame (as
    Pinocchio's ``JointModelPlanar``; an ``<axis>`` other than ``0 0 1`` is an error)."""
    return build(describe_urdf(text, origin), base=base, tip=tip, lock=lock, drop_below_tip=drop_below_tip,
                 floating_base=floating_base)


def _limits(joint: JointDesc, el, jtype: str, where: str):
    lim = el.find("limit")
    if lim is None:
        return
    w = f"{where} <limit>"
    vals = {k: (None if lim.get(k) is None else _float(lim.get(k), w, k))
            for k in ("lower", "upper", "velocity", "effort")}
    if jtype != "continuous":
        lo, hi = vals["lower"], vals["upper"]
        if lo is not None and hi is not None and lo > hi:
            raise SpecError(f"{w}: lower {lo} is above upper {hi}")
        joint.lower, joint.upper = lo, hi
    for k, attr in (("velocity", "velocity_limit"), ("effort", "effort_limit")):
        if vals[k] is not None:
            if vals[k] < 0:
                raise SpecError(f"{w}: {k} must not be negative")
            setattr(joint, attr, vals[k])


def _dynamics(joint: JointDesc, el, where: str):
    d = el.find("dynamics")
    if d is None:
        return
    w = f"{where} <dynamics>"
    for k, attr in (("damping", "viscous"), ("friction", "coulomb")):
        if d.get(k) is not None:
            v = _float(d.get(k), w, k)
            if v < 0:
                raise SpecError(f"{w}: {k} must not be negative")
            setattr(joint, attr, number(v))
