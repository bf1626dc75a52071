"""The identified robot as a description ``symkin`` (and other tools) load: what ``identify --out`` writes.

* A robot from a YAML spec (``dh``, ``mdh``, ``poe``, built-ins included) gets its spec back with the
  same kinematics and parameters and, per joint, the identified ``link`` (mass, centre of mass,
  inertia about the centre of mass, in the link frame -- the spec's own convention), ``motor``
  (``inertia = Ia / r^2`` with the spec's gear ratio ``r``) and ``friction`` (``viscous``,
  ``coulomb``, ``offset``). Inertials that fixed rows carried are folded into the moving link.
* A URDF robot, written as ``.urdf``, gets its URDF back with each moving link's ``<inertial>``
  replaced by the identified body (the links rigidly attached to it, whose inertials the model had
  merged into it, lose theirs) and each joint's ``<dynamics damping friction>`` set to ``fv`` and
  ``fc``. URDF has no field for the rotor inertia ``Ia`` or the torque offset ``off``: they are
  written in an XML comment before the joint, and a warning says so when any is not negligible.
* A URDF serial chain written as ``.yaml``/``.yml`` becomes a ``poe`` spec with every identified
  parameter: each joint's space-frame screw and the tool's home pose from the URDF's frames at
  ``q = 0``, the links at home in base coordinates, ``motor.inertia = Ia`` (gear ratio 1). Trees and
  mimic joints have no YAML form (an error says to write a URDF).
"""
from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET

import numpy as np
import sympy as sp
import yaml

from ..errors import SpecWarning, UserError
from .yamlsafe import load_yaml
from ..model import Convention
from ..identification import parameters as par

SPEC_SUFFIXES = (".yaml", ".yml")


def _num(x) -> float:
    v = float(x)
    return float(f"{v:.12g}") if v != 0 else 0.0


def bodies(robot, pi):
    """Per joint: ``(mass, com, inertia about the COM)`` and ``(Ia, fv, fc, off)`` (``None`` for mimic)."""
    lay = par.layout(robot)
    out = []
    for i, j in enumerate(robot.joints):
        m, c, Ic = par.to_inertial(pi[list(lay.body[i])])
        drive = None
        if j.mimic is None:
            drive = tuple(float(pi[k]) for k in lay.drive[robot.coordinate_of[i]])
        out.append(((m, c, Ic), drive))
    return out


def suffix_for(robot) -> tuple:
    """The file suffixes ``identify --out`` can write for ``robot``."""
    return (".urdf",) + SPEC_SUFFIXES if robot.convention is Convention.URDF else SPEC_SUFFIXES


def kind_of(path) -> str:
    """``"urdf"`` for a ``.urdf`` path, else ``"yaml"``."""
    return "urdf" if str(path).lower().endswith(".urdf") else "yaml"


def model_text(robot, pi, kind, note=""):
    """The identified robot as ``kind`` = ``"urdf"`` or ``"yaml"`` text (see the module docstring)."""
    if robot.convention is Convention.URDF:
        return urdf_text(robot, pi, note) if kind == "urdf" else poe_spec_text(robot, pi, note)
    if kind != "yaml":
        raise UserError(f"{robot.name} comes from a spec; its identified model is a YAML spec (.yaml)")
    return spec_text(robot, pi, note)


def write_model(robot, pi, path, note="", kind=None):
    """Write ``robot`` with the standard parameters ``pi`` to ``path``: ``kind`` ``"urdf"`` or
    ``"yaml"`` (default: from the suffix, ``.urdf`` or ``.yaml``/``.yml``; see the module docstring)."""
    kind = kind or kind_of(path)
    text = model_text(robot, pi, kind, note)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


def spec_text(robot, pi, note=""):
    data = load_yaml(robot.source, robot.name)      # YAML 1.2 numbers, as the spec was read
    if not isinstance(data, dict) or "joints" not in data:
        raise UserError(f"{robot.name}: its spec text is not available to write the identified model")
    moving = [k for k, jd in enumerate(data["joints"]) if jd.get("type", "revolute") != "fixed"]
    if len(moving) != len(robot.joints):
        raise UserError(f"{robot.name}: the spec's joints do not match the model; cannot write it")
    for k, jd in enumerate(data["joints"]):
        if k not in moving:
            jd.pop("link", None)
    for (inertial, drive), k, j in zip(bodies(robot, pi), moving, robot.joints):
        jd = data["joints"][k]
        m, c, I = inertial
        jd["link"] = {"mass": _num(m), "com": [_num(x) for x in c],
                      "inertia": [_num(I[0, 0]), _num(I[1, 1]), _num(I[2, 2]), _num(I[0, 1]), _num(I[0, 2]),
                                  _num(I[1, 2])]}
        Ia, fv, fc, off = drive
        r = float(sp.sympify(j.gear_ratio, strict=True).subs(robot.parameter_values))
        if Ia != 0 or "motor" in jd:
            jd["motor"] = {"inertia": _num(Ia / r ** 2), "gear_ratio": _num(r)}
        jd["friction"] = {"viscous": _num(fv), "coulomb": _num(fc), "offset": _num(off)}
    if note:
        data["description"] = note
    head = f"# {robot.name}: identified by symkin identify{(' -- ' + note) if note else ''}\n"
    return head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def poe_spec_text(robot, pi, note=""):
    """A URDF serial chain as a ``poe`` YAML spec: each joint's space-frame screw and the tool's home
    pose from the URDF's frames at ``q = 0``, the identified links at home in base coordinates."""
    import re
    if not robot.is_chain or len(robot.tips) != 1 or any(j.mimic is not None for j in robot.joints):
        raise UserError(f"{robot.name} is a tree (or has mimic joints), which a YAML spec cannot describe; "
                        f"write the identified model as a URDF (--out FILE.urdf)")
    zero = np.zeros(robot.n)
    joints = []
    used = set()
    for (inertial, drive), j in zip(bodies(robot, pi), robot.joints):
        T = np.asarray(robot.numeric("fk", link=j.link_name)(zero), float)
        R, p = T[:3, :3], T[:3, 3]
        tw = np.array(j.twist.evalf(), float).ravel()
        name = re.sub(r"\W", "_", j.name)
        name = name if re.match(r"^[A-Za-z_]", name) else "q_" + name
        while name in used:
            name += "_"
        used.add(name)
        jd = {"name": name, "type": j.type.value}
        if j.type.value == "prismatic":
            jd["axis"] = [_num(x) for x in R @ tw[:3]]
        else:
            jd["axis"] = [_num(x) for x in R @ tw[3:]]
            jd["point"] = [_num(x) for x in p + np.cross(R @ tw[3:], R @ tw[:3])]
        if j.lower is not None and j.upper is not None:
            jd["limits"] = [_num(j.lower), _num(j.upper)]
        for k in ("velocity_limit", "effort_limit"):
            if getattr(j, k):
                jd[k] = _num(getattr(j, k))
        m, c, Ic = inertial
        Ib = R @ Ic @ R.T
        jd["link"] = {"mass": _num(m), "com": [_num(x) for x in R @ c + p],
                      "inertia": [_num(Ib[0, 0]), _num(Ib[1, 1]), _num(Ib[2, 2]), _num(Ib[0, 1]), _num(Ib[0, 2]),
                                  _num(Ib[1, 2])]}
        Ia, fv, fc, off = drive
        jd["motor"] = {"inertia": _num(Ia), "gear_ratio": 1}
        jd["friction"] = {"viscous": _num(fv), "coulomb": _num(fc), "offset": _num(off)}
        joints.append(jd)
    home = np.asarray(robot.numeric("fk")(zero), float)
    data = {"name": robot.name, "convention": "poe",
            "description": note or f"{robot.name}, identified by symkin identify",
            "gravity": [_num(x) for x in np.array(robot.gravity.evalf(), float).ravel()],
            "home": {"matrix": [[_num(x) for x in row] for row in home]}, "joints": joints}
    if robot.base != sp.eye(4):
        data["base"] = {"matrix": [[_num(x) for x in row] for row in np.array(robot.base.evalf(), float)]}
    head = (f"# {robot.name}: identified by symkin identify, written as a product-of-exponentials spec\n"
            f"# (screws and links at q = 0 from the URDF's frames; the URDF's link frames are not kept)\n")
    return head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def urdf_text(robot, pi, note=""):
    xml = robot.source.split("\n<!-- symkin model:")[0].split("\n<!-- symkin chain:")[0]
    dropped = "drop_below_tip=True" in robot.source
    root = ET.fromstring(xml)
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {el.get("name"): el for el in root.findall("joint")}
    model_joints = {j.name for j in robot.joints}
    children = {}
    for el in joints.values():
        children.setdefault(el.find("parent").get("link"), []).append(el)
    lost = []
    for (inertial, drive), j in zip(bodies(robot, pi), robot.joints):
        link = links[j.link_name]
        stop = ({robot.tip_link} | set(robot.tips)) if dropped else set()
        for el in _folded(link.get("name"), children, model_joints, stop):
            old = links[el].find("inertial")
            if old is not None:
                links[el].remove(old)
        _set_inertial(link, *inertial)
        if drive is None:
            continue
        Ia, fv, fc, off = drive
        el = joints[j.name]
        dyn = el.find("dynamics")
        if dyn is None:
            dyn = ET.SubElement(el, "dynamics")
        dyn.set("damping", repr(_num(fv)))
        dyn.set("friction", repr(_num(fc)))
        if abs(Ia) > 1e-9 or abs(off) > 1e-9:
            lost.append(f"{j.name}: Ia = {Ia:.6g}, off = {off:.6g}")
        idx = list(root).index(el)
        root.insert(idx, ET.Comment(f" symkin identify: {j.name} rotor inertia Ia = {_num(Ia)!r}, "
                                    f"torque offset off = {_num(off)!r} (no URDF field) "))
    if lost:
        warnings.warn("URDF has no field for the rotor inertia or the torque offset: "
                      + "; ".join(lost[:4]) + (" ..." if len(lost) > 4 else "") + " (written as comments)",
                      SpecWarning)
    if note:
        root.insert(0, ET.Comment(" identified by symkin identify: " + note.replace("--", "- -") + " "))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _folded(link, children, model_joints, stop):
    """The links whose inertials the model merged into ``link``: every link below it reached without a
    joint of the model (fixed joints, and the joints the loader locked), but below a tip in ``stop``
    (``--drop-below-tip`` left those out)."""
    out, stack = [], [link]
    while stack:
        here = stack.pop()
        if here in stop and here != link:
            continue
        for el in children.get(here, []):
            if el.get("name") in model_joints:
                continue
            c = el.find("child").get("link")
            out.append(c)
            stack.append(c)
    return out


def _set_inertial(link, m, c, Ic):
    old = link.find("inertial")
    if old is not None:
        link.remove(old)
    el = ET.Element("inertial")
    ET.SubElement(el, "origin", xyz=" ".join(repr(_num(x)) for x in c), rpy="0 0 0")
    ET.SubElement(el, "mass", value=repr(_num(m)))
    ET.SubElement(el, "inertia", ixx=repr(_num(Ic[0, 0])), ixy=repr(_num(Ic[0, 1])), ixz=repr(_num(Ic[0, 2])),
                  iyy=repr(_num(Ic[1, 1])), iyz=repr(_num(Ic[1, 2])), izz=repr(_num(Ic[2, 2])))
    link.insert(0, el)


def check_pd(pi, robot) -> list:
    """The names of the bodies whose pseudo-inertia is not positive definite (for reports and tests)."""
    lay = par.layout(robot)
    bad = []
    for i, cols in enumerate(lay.body):
        if np.linalg.eigvalsh(par.pseudo_inertia(pi[list(cols)]))[0] <= 0:
            bad.append(robot.joints[i].name)
    return bad
