""""Did you mean ...?": the closest known name for a mistyped one, for every "unknown X" message.

One helper for robots, quantities, functions, joints, links, tips, frames, sections, parameters
and option values (and, at the end, the tips of a model: the chain to each, and the tool frame a user
most likely wants, which ``symkin info`` explains and the errors suggest)::

    >>> closest("pumma560", ["puma560", "ur5", "panda"])
    'puma560'
    >>> closest("Jacobian", ["fk", "jacobian", "M"])
    'jacobian'
    >>> did_you_mean("mass", ["fk", "M", "C"], aliases=QUANTITY_ALIASES)
    "; did you mean 'M'?"

The order of the rules: a case-insensitive exact match when it is unique (``Jacobian`` ->
``jacobian``, but ``m`` is not taken for ``M`` when both ``m`` and ``M`` exist); a synonym from
``aliases`` (what other tools call the quantity: ``mass`` -> ``M``, ``rnea`` -> ``tau``); a unique
prefix (``jac`` -> ``jacobian``); then :func:`difflib.get_close_matches` on the lower-cased names
(ratio at least 0.6). ``None`` when nothing is near: no suggestion is better than a wild one.
"""
from __future__ import annotations

import difflib

#: what users of other tools type for symkin's quantities (lower case; see docs/coming_from.md)
QUANTITY_ALIASES = {
    "mass": "M", "mass_matrix": "M", "inertia": "M", "inertia_matrix": "M", "crba": "M", "h": "M",
    "coriolis": "C", "coriolis_matrix": "C", "gravity": "g", "gravload": "g", "gravity_torque": "g",
    "torque": "tau", "torques": "tau", "rnea": "tau", "inverse_dynamics": "tau", "id": "tau",
    "aba": "qdd", "forward_dynamics": "qdd", "fd": "qdd", "accel": "qdd", "acceleration": "qdd",
    "fkine": "fk", "forward_kinematics": "fk", "pose": "fk", "transform": "fk", "t": "fk",
    "jacob0": "jacobian", "jacobe": "jacobian", "j": "jacobian", "jac": "jacobian",
    "compute_joint_jacobian": "jacobian", "jacob_dot": "jacobian_dot", "jdot": "jacobian_dot",
    "inverse_mass": "Minv", "minverse": "Minv", "m_inv": "Minv", "inv_m": "Minv",
    "energy": "kinetic_energy", "ke": "kinetic_energy", "pe": "potential_energy",
    "manip": "manipulability", "yoshikawa": "manipulability",
    "y": "regressor", "regressor_matrix": "regressor", "baseparms": "base_regressor",
}


def closest(word, choices, aliases: dict | None = None) -> str | None:
    """The choice ``word`` most likely meant (see the module docstring), or ``None``."""
    if word is None:
        return None
    word = str(word)
    choices = [str(c) for c in choices]
    if not choices or word in choices:
        return None if word not in choices else word
    low = word.lower()
    same = [c for c in choices if c.lower() == low]
    if len(same) == 1:
        return same[0]
    if aliases:
        target = aliases.get(low) or aliases.get(low.replace("-", "_").replace(" ", "_"))
        if target in choices:
            return target
    if len(low) >= 2:
        prefixed = [c for c in choices if c.lower().startswith(low)]
        if len(prefixed) == 1:
            return prefixed[0]
    lowered = {}
    for c in choices:
        lowered.setdefault(c.lower(), c)
    near = difflib.get_close_matches(low, list(lowered), n=1, cutoff=0.6)
    return lowered[near[0]] if near else None


def did_you_mean(word, choices, aliases: dict | None = None) -> str:
    """``"; did you mean 'x'?"`` to append to a message, or ``""`` when nothing is near."""
    best = closest(word, choices, aliases)
    if best is None or best == str(word):
        return ""
    return f"; did you mean {best!r}?"


def argparse_hint(message: str, parser) -> str:
    """The suggestion for one of argparse's messages: ``invalid choice: 'bodyy' (choose from 'base',
    'space', 'body')`` -> ``; did you mean 'body'?``; ``unrecognized arguments: --frmae body`` -> the
    nearest option of the command (``parser.command_parser``, set by :func:`symkin.cli.build_parser`)."""
    import re
    m = re.search(r"invalid choice: '(.*?)' \(choose from (.*)\)", message)
    if m:
        return did_you_mean(m.group(1), re.findall(r"'([^']*)'", m.group(2)))
    m = re.search(r"unrecognized arguments: (.*)", message)
    if m:
        options = set()
        for p in (parser, getattr(parser, "command_parser", None)):
            if p is not None:
                options.update(o for o in p._option_string_actions if o.startswith("--"))
        for token in m.group(1).split():
            if token.startswith("--"):
                word = token.split("=", 1)[0]
                hint = did_you_mean(word, sorted(options))
                if hint:
                    return hint
    return ""


def tool_frame(names) -> str | None:
    """Of several tips, the one a user most likely means as the tool: ``tool0``, then ``*_tcp`` /
    ``tcp``, ``ee_link`` / ``*_ee*`` / ``*end_effector*``, ``*_hand``, ``*flange*`` (``None`` when no
    name says so)."""
    import re
    names = [str(n) for n in names]
    for pattern in (r"tool0", r"(.*_)?tcp", r"ee_link|.*_ee(_link)?|.*end_?effector.*", r".*_hand",
                    r".*flange.*", r"tool.*"):
        hits = [n for n in names if re.fullmatch(pattern, n, flags=re.IGNORECASE)]
        if len(hits) == 1:
            return hits[0]
    return None


# -- tips explained -------------------------------------------------------------------------
# A description file's model is the union of the chains from the base to its tips (default: every leaf of
# the tree), so a joint is a coordinate because it lies on the chain to some tip: a gripper's finger joint
# becomes one because the fingertip is a leaf. suggest_tool picks the frame a user most likely means as the
# tool: the SRDF's <end_effector parent_link>; a frame named like a tool (tool_frame) among all frames, then
# among the tips; the end of the longest chain (when one tip's chain is the longest).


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
