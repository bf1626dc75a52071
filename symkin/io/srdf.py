"""SRDF files (MoveIt's semantic robot description): named configurations and groups.

An SRDF sits beside a URDF and names what the URDF does not: planning *groups* (joints, links,
chains, other groups), *group states* (named configurations such as ``ready`` or ``home``) and *end
effectors* (the link a group's tool hangs from). symkin reads

* ``<group_state name group>`` with its ``<joint name value>`` children: ``robot.configurations``
  ``{name: q}``, usable as ``--q NAME`` wherever a configuration is typed;
* ``<group>``: its joints (``<joint>``, ``<group>`` members, ``<chain base_link tip_link>`` resolved on
  the model), shown by ``symkin info``;
* ``<end_effector parent_link>``: the tool frame symkin suggests when a robot has several tips.

Everything else (``disable_collisions``, ``virtual_joint``, ``passive_joint``, ``link_sphere_approximation``)
is about collisions and planning, not kinematics or dynamics: ``symkin info`` counts it under
"not used". Where the SRDF is (``find_srdf``): ``--srdf FILE`` (``srdf=`` in :func:`symkin.load`),
else ``STEM.srdf`` beside the URDF, else ``../srdf/STEM.srdf`` (the ``*_description`` layout of
ROS packages and example-robot-data). A group state names joints of the file; a joint the model does
not have as a coordinate (locked, a mimic joint, off the model) is named in a warning when the
configuration is used, and coordinates the state does not name take their neutral value (0, clipped
into the limits).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SpecError
from ..suggest import did_you_mean


@dataclass
class Semantics:
    """What an SRDF says, by name: ``groups`` ``{name: {"joints": [...], "links": [...], "chains":
    [(base, tip)], "groups": [...]}}``, ``states`` ``{name: (group, {joint: value})}``,
    ``end_effectors`` ``[(name, parent_link, group)]`` and the count of elements symkin does not use."""
    path: str
    groups: dict = field(default_factory=dict)
    states: dict = field(default_factory=dict)
    end_effectors: list = field(default_factory=list)
    unused: dict = field(default_factory=dict)


def find_srdf(urdf_path) -> Path | None:
    """The SRDF beside ``urdf_path``: ``STEM.srdf`` in its folder, else ``../srdf/STEM.srdf``."""
    p = Path(str(urdf_path))
    stem = p.name.split(".")[0]
    for candidate in (p.with_name(stem + ".srdf"), p.parent.parent / "srdf" / (stem + ".srdf")):
        if candidate.is_file():
            return candidate
    return None


def read_srdf(path) -> Semantics:
    """Parse the SRDF at ``path`` (no DOCTYPE or ENTITY declarations; one ``SpecError`` line on a
    malformed file or a value that is not a finite number)."""
    from .urdf import parse_xml
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"--srdf {path}: cannot read: {exc}") from None
    root = parse_xml(text, origin=str(path))
    if root.tag != "robot":
        raise SpecError(f"{path}: not an SRDF (the root element is <{root.tag}>, not <robot>)")
    sem = Semantics(path=str(path))
    for el in root:
        tag = el.tag
        if tag == "group":
            name = el.get("name")
            g = {"joints": [], "links": [], "chains": [], "groups": []}
            for m in el:
                if m.tag == "joint" and m.get("name"):
                    g["joints"].append(m.get("name"))
                elif m.tag == "link" and m.get("name"):
                    g["links"].append(m.get("name"))
                elif m.tag == "chain":
                    g["chains"].append((m.get("base_link"), m.get("tip_link")))
                elif m.tag == "group" and m.get("name"):
                    g["groups"].append(m.get("name"))
            sem.groups[name] = g
        elif tag == "group_state":
            name = el.get("name")
            values = {}
            for j in el.findall("joint"):
                raw = j.get("value", "")
                try:
                    v = float(raw.split()[0]) if raw.split() else float("nan")
                except ValueError:
                    v = float("nan")
                if not math.isfinite(v):
                    raise SpecError(f"{path}: group_state {name!r}: joint {j.get('name')!r} value {raw!r} "
                                    f"is not a finite number")
                values[j.get("name")] = v
            if name:
                sem.states[name] = (el.get("group"), values)
        elif tag == "end_effector":
            sem.end_effectors.append((el.get("name"), el.get("parent_link"), el.get("group")))
        else:
            sem.unused[tag] = sem.unused.get(tag, 0) + 1
    return sem


def group_joints(sem: Semantics, robot, name: str, seen=()) -> list[str]:
    """The joints of group ``name``: its joints, its subgroups' and its chains' (on ``robot``'s tree)."""
    g = sem.groups.get(name)
    if g is None or name in seen:
        return []
    out = list(g["joints"])
    for sub in g["groups"]:
        out += group_joints(sem, robot, sub, seen + (name,))
    for base, tip in g["chains"]:
        try:
            body = robot.link(tip).joint
        except ValueError:
            continue
        base_body = robot.link(base).joint if base in robot.link_names else -1
        chain = [i for i in robot.ancestors(body) if i not in robot.ancestors(base_body)]
        out += [robot.joints[i].name for i in chain]
    return list(dict.fromkeys(out))


def attach(robot, srdf=None, origin=None):
    """``robot`` with the SRDF's named configurations (``robot.configurations``) and its semantics
    (``robot.semantics``); ``srdf`` a path, else the one found beside ``origin`` (none: unchanged)."""
    path = Path(str(srdf)) if srdf is not None else (find_srdf(origin) if origin else None)
    if path is None:
        return robot
    if srdf is not None and not path.is_file():
        raise SpecError(f"--srdf {srdf}: no such file")
    sem = read_srdf(path)
    robot.semantics = sem
    robot.configurations = {name: configuration_from_state(robot, values, name, quiet=True)
                            for name, (_, values) in sem.states.items()}
    return robot


def configuration_from_state(robot, values: dict, name: str, quiet: bool = False):
    """The configuration (nq entries) of a group state ``{joint: value}``: coordinates it names take
    its value, the others their neutral value (0 clipped into the limits; a multi-DoF joint its
    identity); joints it names that are not coordinates of this model are a warning (unless ``quiet``)."""
    q = [float(x) for x in robot.neutral()]
    named = set()
    at = 0
    for j in robot.coordinates:
        start, at = at, at + j.nq
        if j.multi_dof:
            continue
        if j.name in values:
            q[start] = float(values[j.name])
            named.add(j.name)
        else:
            lo = -math.inf if j.lower is None else float(j.lower)
            hi = math.inf if j.upper is None else float(j.upper)
            q[start] = min(max(0.0, lo), hi)
    others = [n for n in values if n not in named]
    if others and not quiet:
        why = []
        mimic = {j.name for j in robot.joints if j.mimic is not None}
        for n in others:
            reason = ("locked" if n in robot.locked else "a mimic joint, it follows its master" if n in mimic
                      else "not in the model")
            why.append(f"{n} ({reason})")
        warnings.warn(f"named configuration {name!r}: not coordinates of this model, ignored: {', '.join(why)}",
                      stacklevel=3)
    return q


def named_configuration(robot, name: str, option: str = "--q"):
    """``robot.configurations[name]`` (a fresh list), with the warnings of
    :func:`configuration_from_state`; an unknown name is a ``SpecError`` with the choices."""
    sem = robot.semantics
    if name in robot.configurations and sem is not None and name in sem.states:
        return configuration_from_state(robot, sem.states[name][1], name)
    if name in robot.configurations:
        return list(robot.configurations[name])
    if not robot.configurations:
        if sem is not None:
            where = f"{Path(sem.path).name} names none"
        elif robot.convention.value in ("urdf", "mjcf"):
            where = "no SRDF was found beside the description file"
        else:
            where = "a built-in robot or a spec has none of its own"
        raise SpecError(f"{option} {name!r}: not a number, and {robot.name} has no named configurations "
                        f"({where}; give --srdf FILE with <group_state> elements, or the numbers)")
    names = sorted(robot.configurations)
    raise SpecError(f"{option} {name!r}: no named configuration {name!r}{did_you_mean(name, names)} "
                    f"(named configurations: {', '.join(names)})")
