"""What a loaded robot is, for ``symkin info``: its joints (type, limits, role), frames, tips and why,
locked and mimic joints, masses, ``nq``/``nv``, the base, named configurations, the quantities one
can ask for, and what the loader noted.

:func:`describe` returns a JSON-ready dict (the ``--json`` output); :func:`text` prints it for a person.
Every fact is read from the :class:`~symkin.robot.Robot` symkin models, so what ``info`` says is what
``eval``, ``derive`` and ``export`` compute with.
"""
from __future__ import annotations

import sympy as sp

from ..suggest import chains, coordinate_tips, suggest_tool


def _num(x, values=None):
    """A float for a number (after the parameters' ``values``), a string for a symbolic expression,
    ``None`` for ``None``."""
    if x is None:
        return None
    if values and isinstance(x, sp.Basic):
        x = x.subs(values)
    try:
        return float(x)
    except (TypeError, ValueError):
        return str(x)


def _parent(robot, j) -> str:
    return "base" if j.parent < 0 else robot.joints[j.parent].name


def describe(robot, source: str, default_tips: bool | None = None, warnings=()) -> dict:
    """The facts of ``robot`` (loaded from ``source``) as a dict of JSON values."""
    from ..quantities import QUANTITIES, evaluable
    on = coordinate_tips(robot)
    values = robot.parameter_values
    joints = []
    moved = {}
    for lk in robot.links:
        moved.setdefault(lk.joint, lk.name)
    for i, j in enumerate(robot.joints):
        row = {"name": j.name, "type": j.type.value, "role": "mimic" if j.mimic is not None else "coordinate",
               "parent": _parent(robot, j), "link": j.link_name or moved.get(i), "lower": _num(j.lower), "upper": _num(j.upper),
               "velocity_limit": _num(j.velocity_limit), "effort_limit": _num(j.effort_limit),
               "mass": _num(j.link.mass, values), "tips": on.get(j.name, []), "nq": j.nq, "nv": j.nv}
        if j.mimic is not None:
            row["mimic"] = {"master": robot.joints[j.mimic.master].name, "multiplier": _num(j.mimic.multiplier),
                            "offset": _num(j.mimic.offset)}
        joints.append(row)
    total = sum((sp.sympify(j.link.mass) for j in robot.joints), sp.Integer(0))
    constrained = bool(robot.constraints)
    quantities = [n for n in evaluable()
                  if constrained or not QUANTITIES[n].build.__module__.startswith("symkin.constraints")]
    tool, reason = suggest_tool(robot)
    sem = robot.semantics
    groups = {}
    if sem is not None:
        from .srdf import group_joints
        groups = {name: group_joints(sem, robot, name) for name in sem.groups}
    frames = [{"name": lk.name, "moved_by": "base" if lk.joint < 0 else robot.joints[lk.joint].name}
              for lk in robot.links]
    return {
        "robot": robot.name, "source": str(source), "convention": robot.convention.value,
        "n": robot.n, "nq": robot.nq, "nv": robot.nv, "floating": bool(robot.floating),
        "base": robot.base_link or "base", "gravity": [_num(g) for g in robot.gravity],
        "joints": joints,
        "coordinates": [j.name for j in robot.coordinates],
        "mimic": [j["name"] for j in joints if j["role"] == "mimic"],
        "locked": dict(robot.locked),
        "frames": frames,
        "tips": list(robot.tips), "default_tips": default_tips,
        "tool": tool, "tool_reason": reason, "tips_explained": explain(robot, default_tips),
        "total_mass": _num(total, values),
        "configurations": {k: [float(x) for x in v] for k, v in robot.configurations.items()},
        "srdf": None if sem is None else {"path": sem.path, "groups": groups,
                                          "end_effectors": [{"name": n, "parent_link": p, "group": g}
                                                            for n, p, g in sem.end_effectors],
                                          "not_used": dict(sem.unused)},
        "constraints": [c.name for c in robot.constraints],
        "quantities": quantities,
        "free_parameters": [str(s) for s in robot.free_parameters],
        "notes": list(robot.notes), "warnings": [str(w) for w in warnings],
    }


def _range(lo, hi, unit) -> str:
    if lo is None and hi is None:
        return "unlimited"
    f = (lambda x: "-inf" if x is None else (f"{x:.4g}" if isinstance(x, float) else str(x)))
    return f"[{f(lo)}, {f(hi) if hi is not None else 'inf'}] {unit}"


def _base_role(info: dict) -> str:
    """``the world frame``, or for a base link that floats (``--floating-base`` on a description) the
    free-flyer that moves it."""
    root = info["joints"][0] if info["joints"] else None
    if info["floating"] and root is not None and root["type"] == "free" and root["link"] == info["base"]:
        return f"the floating body, on the free-flyer {root['name']!r} from the world frame"
    return "the world frame"


def text(info: dict) -> str:
    """``describe``'s dict as the report ``symkin info`` prints."""
    lines = [f"{info['robot']} ({info['convention']}, from {info['source']})",
             f"  nq = {info['nq']} configuration entries, nv = {info['nv']} velocities; {len(info['joints'])} joints "
             f"({len(info['coordinates'])} coordinates, {len(info['mimic'])} mimic)"
             + ("; floating base" if info["floating"] else ""),
             f"  base: {info['base']} ({_base_role(info)}); gravity {info['gravity']}"]
    total = info["total_mass"]
    lines.append(f"  moving mass: {total:.6g} kg" if isinstance(total, float) else f"  moving mass: {total}")
    lines.append("")
    lines.append("joints (in q order; parent, moved link, limits, moving mass):")
    width = max([len(j["name"]) for j in info["joints"]] + [5])
    for j in info["joints"]:
        unit = "m" if j["type"] == "prismatic" else "rad"
        role = "" if j["role"] == "coordinate" else \
            f"  mimic: {j['mimic']['multiplier']:g} * {j['mimic']['master']} + {j['mimic']['offset']:g}" \
            if isinstance(j["mimic"]["multiplier"], float) else f"  mimic of {j['mimic']['master']}"
        mass = j["mass"]
        m = f"{mass:.4g} kg" if isinstance(mass, float) else f"{mass}"
        lim = _range(j["lower"], j["upper"], unit) if j["nq"] == 1 else f"nq {j['nq']}, nv {j['nv']}"
        extra = []
        if j["velocity_limit"] is not None:
            extra.append(f"v <= {j['velocity_limit']:.4g}" if isinstance(j["velocity_limit"], float)
                         else f"v <= {j['velocity_limit']}")
        if j["effort_limit"] is not None:
            extra.append(f"effort <= {j['effort_limit']:.4g}" if isinstance(j["effort_limit"], float)
                         else f"effort <= {j['effort_limit']}")
        lines.append(f"  {j['name']:<{width}}  {j['type']:<9}  {j['parent']} -> {j['link']}  {lim}"
                     + (f" ({', '.join(extra)})" if extra else "") + f"  {m}{role}")
    if info["locked"]:
        lines.append("locked (folded into constants, not coordinates): "
                     + ", ".join(f"{k} = {v:g}" for k, v in info["locked"].items()))
    lines.append("")
    lines += info["tips_explained"]
    frames = info["frames"]
    shown = ", ".join(f["name"] for f in frames[:20]) + (f", ... ({len(frames)} frames)" if len(frames) > 20 else "")
    lines.append(f"frames (--link NAME): {shown}")
    if info["configurations"]:
        lines.append("")
        lines.append(f"named configurations (--q NAME, from {info['srdf']['path']}):")
        for name, q in info["configurations"].items():
            lines.append(f"  {name}: {', '.join(f'{x:.6g}' for x in q)}")
    if info["srdf"] is not None:
        sr = info["srdf"]
        if sr["groups"]:
            lines.append("SRDF groups: " + "; ".join(f"{g} ({', '.join(js) or 'no joints of the model'})"
                                                     for g, js in sr["groups"].items()))
        if sr["not_used"]:
            lines.append("SRDF elements not used (collisions and planning): "
                         + ", ".join(f"{k} x{v}" for k, v in sr["not_used"].items()))
    if info["constraints"]:
        lines.append(f"constraints: {', '.join(info['constraints'])}")
    if info["free_parameters"]:
        lines.append(f"symbolic parameters without a value (--param NAME=VALUE): {', '.join(info['free_parameters'])}")
    lines.append("")
    lines.append("quantities (symkin eval ROBOT QUANTITY): " + ", ".join(info["quantities"]))
    if len(info["tips"]) > 1:
        lines.append("  fk, jacobian, jacobian_dot, statics and the other frame quantities need --link FRAME "
                     "(several tips)")
    for note in info["notes"]:
        lines.append(f"note: {note}")
    for w in info["warnings"]:
        lines.append(f"warning: {w}")
    return "\n".join(lines)


def explain(robot, default_tips: bool | None = None) -> list[str]:
    """Lines that say which frames are the tips and why, why each coordinate is one (when there are
    several tips), and how to choose another tool frame."""
    tips = list(robot.tips)
    lines = []
    if default_tips is None:
        how = ""
    elif default_tips:
        how = " (by default every leaf of the tree is a tip, so the model is the whole tree)"
    else:
        how = " (chosen with --tip)"
    if robot.convention.value not in ("urdf", "mjcf"):
        how = " (the spec's tool frame)" if tips == ["tool"] else how
    lines.append(f"tips: {', '.join(tips)}{how}")
    if len(tips) > 1:
        on = coordinate_tips(robot)
        tool, _ = suggest_tool(robot)
        main = set(chains(robot).get(tool, []))
        if tool is not None:
            side = [j for j in robot.coordinates if not j.multi_dof and j.name not in main and on.get(j.name)]
            for j in side[:12]:
                lines.append(f"  {j.name} is a coordinate because it is on the chain to the tip {on[j.name][0]}")
            if len(side) > 12:
                lines.append(f"  ... and {len(side) - 12} more joints off the chain to {tool}")
        else:
            coords = {j.name for j in robot.coordinates}
            per_tip = chains(robot)
            for t in tips[:12]:
                names = [n for n in per_tip.get(t, []) if n in coords]
                lines.append(f"  chain to {t}: {', '.join(names) or 'no coordinates'}")
            if len(tips) > 12:
                lines.append(f"  ... and {len(tips) - 12} more tips")
    tool, reason = suggest_tool(robot)
    if len(tips) > 1:
        if tool is not None:
            lines.append(f"tool frame: probably {tool} ({reason}); --tip {tool} models the chain to it alone "
                         f"(the joints off it locked at 0, clipped into the limits), or keep the whole tree and "
                         f"name it per quantity with --link {tool} (link= in Python)")
        else:
            lines.append("tool frame: name one with --tip LINK (the chain to it alone) or --link LINK per quantity")
    return lines
