"""Tips explained: which frames are a model's tips, why each coordinate is one, and the tool frame a
user most likely wants.

A description file's model is the union of the chains from the base to its tips (default: every
leaf of the tree, :mod:`symkin.io.tree_builder`), so a joint is a coordinate because it lies on the
chain to some tip: a gripper's finger joint becomes a coordinate because the fingertip is a leaf.
:func:`suggest_tool` picks the frame a user most likely means as the tool, in this order: the SRDF's
``<end_effector parent_link>``; a frame named like a tool (``tool0``, ``*_tcp``, ``ee_link``,
``*_hand``, ``*flange*``: :func:`symkin.suggest.tool_frame`) among all frames, then among the tips;
the end of the longest chain (when one tip's chain is the longest).
"""
from __future__ import annotations

from ..suggest import tool_frame


def chains(robot) -> dict:
    """``{tip: [names of the joints from the base to it]}`` (mimic joints included)."""
    out = {}
    for t in robot.tips:
        try:
            body = robot.link(t).joint
        except ValueError:
            continue
        out[t] = [robot.joints[i].name for i in robot.ancestors(body)]
    return out


def coordinate_tips(robot) -> dict:
    """``{joint: [the tips whose chain it is on]}`` for every joint of the model."""
    out = {j.name: [] for j in robot.joints}
    for tip, names in chains(robot).items():
        for n in names:
            out[n].append(tip)
    return out


def suggest_tool(robot):
    """``(frame, reason)`` of the tool frame a user most likely wants, or ``(None, None)``."""
    names = robot.link_names
    sem = getattr(robot, "semantics", None)
    if sem is not None:
        ees = [parent for _, parent, _ in sem.end_effectors if parent in names]
        if len(set(ees)) == 1:
            return ees[0], f"the end effector of {sem.path.replace(chr(92), '/').rsplit('/', 1)[-1]}"
    for pool, where in ((names, "frames"), (robot.tips, "tips")):
        best = tool_frame(pool)
        if best is not None:
            return best, "named like a tool frame"
    lengths = {t: len(c) for t, c in chains(robot).items()}
    if lengths:
        longest = max(lengths.values())
        ends = [t for t, n in lengths.items() if n == longest]
        if len(ends) == 1 and len(lengths) > 1:
            return ends[0], f"the end of the longest chain ({longest} joints)"
    return None, None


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


def length_hint(robot, given: int) -> str:
    """For a configuration of the wrong length on a robot of several tips: which joints the model
    has because of which tip, and the ``--tip`` that leaves them out (``""`` when it does not help)."""
    if len(robot.tips) < 2:
        return ""
    tool, reason = suggest_tool(robot)
    if tool is None:
        shown = ", ".join(robot.tips[:6]) + (f", ... ({len(robot.tips)} tips)" if len(robot.tips) > 6 else "")
        return f" (the model is the union of the chains to its tips {shown}; --tip LINK keeps one; symkin info lists them)"
    main = set(chains(robot).get(tool, []))
    on = coordinate_tips(robot)
    side = [j.name for j in robot.coordinates if not j.multi_dof and j.name not in main]
    if not side:
        return ""
    shown = ", ".join(f"{n} (on the chain to the tip {on[n][0]})" if on.get(n) else n for n in side[:4])
    more = f" and {len(side) - 4} more" if len(side) > 4 else ""
    return (f"; the model holds the chain to every tip (by default every leaf), so {shown}{more} {'is a coordinate' if len(side) == 1 else 'are coordinates'}"
            f": --tip {tool} models the chain to {tool} alone ({reason}; {len(robot.coordinates) - len(side)} "
            f"coordinates)")
