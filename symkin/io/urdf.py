"""URDF -> :class:`symkin.model.Robot`: the serial chain between two links.

The chain runs from ``base`` (default: the root link) to ``tip`` (default: the single
leaf below ``base``; with several leaves the error lists them). The world frame is the
``base`` link's frame (``robot.base`` is the identity) and the tool frame is the ``tip``
link's frame. Along the chain

* a ``revolute``/``prismatic``/``continuous`` joint becomes a :class:`~symkin.model.Joint` with
  ``pre = origin(xyz, rpy)``, the unit twist of its ``<axis>`` (default ``1 0 0``) in the
  child link frame and ``post = I``: the URDF link frames are symkin's link frames;
* ``continuous`` is a revolute joint without position limits;
* a ``fixed`` joint is folded into a constant: the next moving joint's ``pre``, or the
  robot's ``tool`` after the last moving joint (so ``T_world_tool`` is the pose of ``tip``);
* ``floating`` and ``planar`` joints, and a ``<mimic>`` joint on the chain, are errors.

Mass properties follow Pinocchio's URDF parser, so that the dynamics agree with it: a
moving link's inertial is its own ``<inertial>`` (origin ``xyz``/``rpy`` converted into the
link frame) plus those of all links rigidly attached to it by fixed joints, except links
below ``tip``, which are not part of the robot. Links before the first moving joint belong
to the fixed base and carry no dynamics. A moving branch that leaves the chain elsewhere (a
second arm on a torso, say) is left out with a :class:`~symkin.spec.SpecWarning`. ``<limit>`` gives the limits,
``<dynamics damping friction>`` the viscous and Coulomb friction.

The text is parsed by :mod:`xml.etree.ElementTree` after refusing DOCTYPE and entity
declarations (no entity expansion, no "billion laughs"); every problem is a
:class:`~symkin.expr.SpecError` naming the element (``joint 'j3': ...``).
"""
from __future__ import annotations

import math
import re
import warnings
import xml.etree.ElementTree as ET

import sympy as sp

from .. import lie
from .. import limits
from ..engines import SYMPY
from ..names import check_model_names, sanitize_robot_name
from ..physical import check_physical
from .expr import SpecError, number
from ..model import Convention, Inertial, Joint, JointType
from ..robot import Robot
from .spec import SpecWarning, check_inertia, combine_inertials

MOVING = {"revolute": JointType.REVOLUTE, "continuous": JointType.REVOLUTE, "prismatic": JointType.PRISMATIC}
UNSUPPORTED = {"floating": "a floating joint (6 DoF) is not part of a serial arm",
               "planar": "a planar joint (3 DoF) is not supported; symkin chains have 1-DoF joints"}
KNOWN_TYPES = set(MOVING) | {"fixed"} | set(UNSUPPORTED)
_FORBIDDEN = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)


def sanitize_name(name: str | None, fallback: str = "robot") -> str:
    """The robot name of a URDF's ``<robot name>``: :func:`symkin.names.sanitize_robot_name`
    (``2dof_planar`` -> ``robot_2dof_planar``; a name every backend accepts)."""
    return sanitize_robot_name(name, fallback)


# ----------------------------------------------------------------------------
# small parsers


def _floats(text, count, where, attr):
    if text is None:
        return None
    parts = text.split()
    if len(parts) != count:
        raise SpecError(f"{where}: {attr}={text!r}: expected {count} numbers")
    return [_float(p, where, attr) for p in parts]


def _float(text, where, attr):
    try:
        x = float(text)
    except (TypeError, ValueError):
        raise SpecError(f"{where}: {attr}={text!r} is not a number") from None
    if not math.isfinite(x):
        raise SpecError(f"{where}: {attr}={text!r} is not a finite number")
    return x


def _origin(elem, where):
    """``<origin xyz rpy>`` of ``elem`` -> (4x4 SymPy, xyz list, rpy list)."""
    o = elem.find("origin")
    xyz, rpy = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    if o is not None:
        xyz = _floats(o.get("xyz"), 3, f"{where} <origin>", "xyz") or xyz
        rpy = _floats(o.get("rpy"), 3, f"{where} <origin>", "rpy") or rpy
    xyz_s, rpy_s = [number(x) for x in xyz], [number(x) for x in rpy]
    return lie.xyz_rpy(xyz_s, rpy_s, SYMPY), xyz_s, rpy_s


def _axis(elem, where):
    a = elem.find("axis")
    values = [1.0, 0.0, 0.0]
    if a is not None and a.get("xyz") is not None:
        values = _floats(a.get("xyz"), 3, f"{where} <axis>", "xyz")
    norm = math.sqrt(sum(x * x for x in values))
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


def _inertial(link_elem, where) -> Inertial:
    """The link's ``<inertial>`` in the link frame (zero when there is none)."""
    el = link_elem.find("inertial")
    if el is None:
        return Inertial.zero()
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
    check_inertia(I, f"{where} <inertia>")
    R = T[0:3, 0:3]
    if R != sp.eye(3):
        I = R * I * R.T
        I = (I + I.T) / 2
    return Inertial(number(mass), T[0:3, 3:4], I)


# ----------------------------------------------------------------------------
# the tree


class _Tree:
    def __init__(self, root_elem):
        self.links = {}        # name -> element
        self.joints = {}       # name -> element
        self.parent = {}       # child link -> joint name
        self.children = {}     # link -> [joint names], document order
        for el in root_elem.findall("link"):
            name = el.get("name")
            if not name:
                raise SpecError("<link> without a name")
            if name in self.links:
                raise SpecError(f"link {name!r}: defined twice")
            self.links[name] = el
            self.children[name] = []
        for el in root_elem.findall("joint"):
            name = el.get("name")
            if not name:
                raise SpecError("<joint> without a name")
            where = f"joint {name!r}"
            if name in self.joints:
                raise SpecError(f"{where}: defined twice")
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
                if e.get("link") not in self.links:
                    raise SpecError(f"{where}: <{tag}> link {e.get('link')!r} is not defined "
                                    f"(links: {_some(self.links)})")
                ends.append(e.get("link"))
            p, c = ends
            if c in self.parent:
                raise SpecError(f"link {c!r} has two parent joints, {self.parent[c]!r} and {name!r}: "
                                f"a kinematic loop; a URDF must be a tree")
            self.joints[name] = el
            self.parent[c] = name
            self.children[p].append(name)
        if not self.links:
            raise SpecError("the URDF has no <link>")
        if len(self.links) > limits.MAX_LINKS:
            raise SpecError(f"the URDF has {len(self.links)} links; symkin reads at most {limits.MAX_LINKS}")
        self.roots = [n for n in self.links if n not in self.parent]
        if not self.roots:
            raise SpecError("the joints form a loop: every link has a parent, so there is no root link")
        reached = set()
        for r in self.roots:
            reached |= set(self.subtree(r))
        cut = [n for n in self.links if n not in reached]
        if cut:
            raise SpecError(f"the joints form a loop through links {_some(cut)}; a URDF must be a tree")

    def jparent(self, joint):
        return self.joints[joint].find("parent").get("link")

    def jchild(self, joint):
        return self.joints[joint].find("child").get("link")

    def jtype(self, joint):
        return self.joints[joint].get("type")

    def subtree(self, link):
        """Links at and below ``link``, depth first in document order."""
        out, stack = [], [link]
        while stack:
            n = stack.pop()
            out.append(n)
            stack.extend(self.jchild(j) for j in reversed(self.children[n]))
        return out

    def path(self, base, tip):
        """Joint names from ``base`` down to ``tip``, or None when tip is not below base."""
        joints, n = [], tip
        while n != base:
            j = self.parent.get(n)
            if j is None:
                return None
            joints.append(j)
            n = self.jparent(j)
        return joints[::-1]


def _some(names, k=8):
    names = list(names)
    shown = ", ".join(repr(n) for n in names[:k])
    return shown + (f", ... ({len(names)} in all)" if len(names) > k else "")


# ----------------------------------------------------------------------------
# the loader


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


def load_urdf_text(text: str, origin: str = "<urdf>", base: str | None = None,
                   tip: str | None = None) -> Robot:
    """Build the serial chain ``base`` -> ``tip`` of a URDF (see the module docstring)."""
    root = parse_xml(text, origin)
    tree = _Tree(root)

    for role, name in (("base", base), ("tip", tip)):
        if name is not None and name not in tree.links:
            raise SpecError(f"{origin}: --{role} {name!r} is not a link of the URDF (links: {_some(tree.links)})")
    if base is None:
        if len(tree.roots) > 1:
            raise SpecError(f"{origin}: several root links ({_some(tree.roots)}); pick one with --base")
        base = tree.roots[0]
    if tip is None:
        leaves = [n for n in tree.subtree(base) if not tree.children[n]]
        if len(leaves) != 1:
            raise SpecError(f"{origin}: the tree below {base!r} has {len(leaves)} leaves "
                            f"({_some(leaves, 12)}); pick the end link with --tip")
        tip = leaves[0]
    path = tree.path(base, tip)
    if path is None:
        raise SpecError(f"{origin}: --tip {tip!r} is not below --base {base!r}")

    # the joints of the chain --------------------------------------------------
    limits.check_joint_count(sum(1 for j in path if tree.jtype(j) in MOVING), f"{origin}: the chain {base} -> {tip}")
    check_model_names([(f"joint {j!r}", j) for j in path if tree.jtype(j) in MOVING], where=_basename(origin))
    joints: list[Joint] = []
    pending = sp.eye(4)
    for jname in path:
        el = tree.joints[jname]
        where = f"joint {jname!r}"
        jtype = el.get("type")
        if jtype in UNSUPPORTED:
            raise SpecError(f"{where}: type {jtype!r} is not supported: {UNSUPPORTED[jtype]}")
        if el.find("mimic") is not None:
            raise SpecError(f"{where}: a <mimic> joint on the chain is not supported "
                            f"(its motion is tied to joint {el.find('mimic').get('joint')!r}); "
                            f"choose a --tip above it")
        T, xyz, rpy = _origin(el, where)
        if jtype == "fixed":
            pending = pending * T
            continue
        ax = _axis(el, where)
        jt = MOVING[jtype]
        twist = sp.Matrix.vstack(ax, sp.zeros(3, 1)) if jt is JointType.PRISMATIC \
            else sp.Matrix.vstack(sp.zeros(3, 1), ax)
        joint = Joint(name=jname, type=jt, twist=twist, pre=pending * T, post=sp.eye(4),
                      link_name=tree.jchild(jname),
                      table={"xyz": xyz, "rpy": rpy, "axis": list(ax), "urdf_type": jtype})
        pending = sp.eye(4)
        _limits(joint, el, jtype, where)
        _dynamics(joint, el, where)
        joints.append(joint)
    if not joints:
        raise SpecError(f"{origin}: no revolute, continuous or prismatic joint between {base!r} and {tip!r}")

    # mass properties -------------------------------------------------------------
    below_tip = set(tree.subtree(tip)) - {tip}
    dropped = _moving_side_branches(tree, base, set(path), below_tip)
    if dropped:
        which = (f"joint {dropped[0]!r} starts a moving branch" if len(dropped) == 1 else
                 f"joints {_some(dropped, 8)} start moving branches")
        warnings.warn(f"{_basename(origin)}: {which} off the chain {base} -> {tip}, "
                      f"left out of the model with {'its' if len(dropped) == 1 else 'their'} masses",
                      SpecWarning)
    for joint in joints:
        joint.link = _rigid_body(tree, joint.link_name, below_tip)

    name = sanitize_name(root.get("name"), fallback=_stem(origin))
    source = f"{text}\n<!-- symkin chain: base={base} tip={tip} -->\n"
    return check_physical(Robot(name=name, convention=Convention.URDF, joints=joints, tool=pending, source=source,
                                base_link=base, tip_link=tip))


def _basename(origin):
    return re.split(r"[\\/]", origin)[-1]


def _stem(origin):
    s = _basename(origin)
    return s.rsplit(".", 1)[0] if "." in s else s


def _moving_side_branches(tree: _Tree, base: str, chain: set, below_tip: set) -> list[str]:
    """The first moving joints of branches that leave the chain (not below ``tip``): not modelled."""
    out, stack = [], [base]
    while stack:
        n = stack.pop()
        for j in tree.children[n]:
            c = tree.jchild(j)
            if c in below_tip:
                continue
            if j in chain or tree.jtype(j) == "fixed":
                stack.append(c)
            else:
                out.append(j)
    return sorted(out)


def _rigid_body(tree: _Tree, link: str, excluded: set) -> Inertial:
    """The inertial of ``link`` and every link fixed to it (not in ``excluded``), in ``link``'s frame."""
    total = _inertial(tree.links[link], f"link {link!r}")
    stack = [(link, sp.eye(4))]
    while stack:
        n, T_n = stack.pop()
        for j in tree.children[n]:
            c = tree.jchild(j)
            if tree.jtype(j) != "fixed" or c in excluded:
                continue
            T_c = T_n * _origin(tree.joints[j], f"joint {j!r}")[0]
            total = combine_inertials(total, _inertial(tree.links[c], f"link {c!r}"), T_c)
            stack.append((c, T_c))
    return total


def _limits(joint: Joint, el, jtype: str, where: str):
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


def _dynamics(joint: Joint, el, where: str):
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
