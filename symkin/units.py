"""Joint vectors as users type them: lengths and finiteness (:func:`vector`), unit quaternions
(:func:`configuration`, the errors name the option), and ``--degrees`` (``deg=True`` in the API) reads the positions of
revolute joints in degrees, and a configuration that looks wrong is a warning, not an error.

Only positions are converted (``--q``, ``--q0``, ``--target-q``, ``draw --q``, the roll, pitch and
yaw of ``ik --pose``); prismatic joints stay in metres, velocities, accelerations and every printed
result stay SI (rad, rad/s, m); on a robot with multi-DoF joints ``q`` has nq entries and only those of
its 1-DoF joints are positions (a free-flyer's position and quaternion are neither converted nor checked
against limits: :func:`position_entries`). The warnings (``warnings.warn``: the CLI prints one ``warning:``
line each; the value is still computed):

* a revolute joint's ``|q| > 2 pi`` read in radians: it looks like degrees (``--degrees``?);
* a coordinate outside its joint limits (a zero-width range ``lower == upper``, which URDFs write as a
  placeholder beside the effort and velocity limits, is not checked).
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from .errors import InputError
from .floating import unit_errors
from .model import JointType
from .suggest import chains, coordinate_tips, suggest_tool


def position_entries(robot) -> list:
    """``[(joint name, index in q, revolute?)]`` of the 1-DoF coordinates: the entries of ``q`` (nq of them)
    that are joint positions. A multi-DoF joint's entries (a free-flyer's position and quaternion, a
    ball's quaternion, a planar joint's x, y, cos, sin) are none: neither converted from degrees nor
    checked against 1-DoF limits."""
    out, iq = [], 0
    for j in robot.coordinates:
        if not j.multi_dof:
            out.append((j.name, iq, j.type is JointType.REVOLUTE))
        iq += j.nq
    return out


def revolute_mask(robot) -> list[bool]:
    """Per entry of ``q`` (nq): is it an angle (a revolute joint's position)?"""
    mask = [False] * robot.nq
    for _, i, rev in position_entries(robot):
        mask[i] = rev
    return mask


def to_radians(robot, q, degrees: bool = True) -> list:
    """``q`` with its revolute entries converted from degrees (when ``degrees``); other entries as given.
    A vector of the wrong length is returned as is (the caller's length check names it)."""
    q = [float(x) for x in q]
    if not degrees or len(q) != robot.nq:
        return q
    return [math.radians(x) if rev else x for x, rev in zip(q, revolute_mask(robot))]


def check_configuration(robot, q, option: str = "--q", degrees: bool = False, limits: bool = True) -> None:
    """Warn (never raise) when ``q`` (radians and metres) looks like degrees or leaves the joint limits
    (``limits=False``: a caller that refuses a configuration outside them says so itself)."""
    q = [float(x) for x in q]
    if len(q) != robot.nq:
        return
    entries = position_entries(robot)
    if not degrees:
        big = [f"{n} = {q[i]:g}" for n, i, rev in entries if rev and abs(q[i]) > 2 * math.pi]
        if big:
            warnings.warn(f"{option}: {', '.join(big)} rad (|q| > 2 pi on a revolute joint): degrees? "
                          f"give --degrees (deg=True) if so", stacklevel=2)
    out = []
    for n, i, rev in entries if limits else ():
        x, lo, hi = q[i], robot.lower[i], robot.upper[i]
        if hi > lo and (x < lo - 1e-9 or x > hi + 1e-9):     # lower == upper: a URDF's placeholder, no range
            unit = "deg" if (degrees and rev) else ("rad" if rev else "m")
            scale = (180 / math.pi) if (degrees and rev) else 1.0
            out.append(f"{n} = {x * scale:g} outside [{lo * scale:g}, {hi * scale:g}] {unit}")
    if out:
        warnings.warn(f"{option}: {'; '.join(out)} (the joint limits); computed anyway", stacklevel=2)


def joint_positions(robot, q, option: str = "--q", degrees: bool = False, limits: bool = True) -> list:
    """``q`` as typed -> radians/metres, with the warnings of :func:`check_configuration`."""
    q = to_radians(robot, q, degrees)
    check_configuration(robot, q, option, degrees, limits)
    return q


def vector(value, n, name, expected=None):
    """A finite vector of ``n`` numbers; ``expected`` says what ``n`` is (default: the robot's joints)."""
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape[0] != n:
        raise InputError(f"--{name} has {v.shape[0]} values; {expected or f'the robot has {n} joints'}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"--{name} contains a value that is not a finite number")
    return v


def expected_sizes(robot, which) -> str:
    """What the vectors of a multi-DoF robot hold (``which``: ``"nq"`` or ``"nv"``), for a length error."""
    return (f"{robot.name} has nq = {robot.nq} configuration entries and nv = {robot.nv} velocity entries "
            f"(docs/conventions.md)" if which == "nq" else
            f"velocities, accelerations and torques have nv = {robot.nv} entries (nq = {robot.nq})")


def configuration(robot, q, name="q"):
    """``q`` checked: ``nq`` finite numbers whose quaternions (and ``cos, sin`` pairs) are unit to 1e-6."""
    if not robot.multi_dof:
        size = np.asarray(q, dtype=float).size
        if size != robot.n and len(robot.tips) > 1:
            hint = length_hint(robot, size)
            return vector(q, robot.n, name, f"the robot has {robot.n} joints{hint}" if hint else None)
        return vector(q, robot.n, name)
    v = vector(q, robot.nq, name, expected_sizes(robot, "nq"))
    bad = unit_errors(robot, v)
    if bad:
        joint, norm = bad[0]
        raise InputError(f"--{name}: the quaternion of joint {joint!r} has norm {norm:.9g}, not 1 "
                         f"(a rotation needs a unit quaternion [qx, qy, qz, qw])")
    return v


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
