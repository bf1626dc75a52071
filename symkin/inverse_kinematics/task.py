"""Task masks, and what an arm can match of a target pose.

The six task components are the rows of the base Jacobian (docs/conventions.md):

* ``x``, ``y``, ``z`` -- the tool origin's position, world axes [m];
* ``rx``, ``ry``, ``rz`` -- rotation about the world x, y, z axes [rad]: the components of the
  world-frame rotation error ``w`` with ``R_target = exp([w]) R(q)``. ``roll``, ``pitch`` and
  ``yaw`` are accepted for them (``yaw`` is exactly the yaw of ``R = Rz(yaw) Ry(pitch) Rx(roll)``
  for an arm that turns about z only, e.g. a planar arm or a SCARA).

A mask (``mask=("x", "y", "yaw")``, ``--mask x,y,yaw``) asks for those components only; the
others are free. The errors reported are then those of the masked components: the position
error is the norm of the masked position components, the rotation error the rotation angle
when ``rx, ry, rz`` are all masked, else the norm of the masked components of ``w`` (0 when no
rotation is masked).

:func:`full_pose_check` says whether an arm can match a full 6-D target at all: a component
whose Jacobian row vanishes identically (a planar arm's ``z``, ``rx``, ``ry``) is constant, so
a target that differs there is out of reach; and an arm with fewer joints than the components
it moves in (the planar 2R: 2 joints, ``x, y, rz``) meets a full pose only by coincidence. The
hint names the components it can meet (``robot.task_rows()``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..suggest import did_you_mean

COMPONENTS = ("x", "y", "z", "rx", "ry", "rz")
ALIASES = {"roll": "rx", "pitch": "ry", "yaw": "rz"}
POSITION = (True, True, True, False, False, False)
FULL = (True,) * 6


def parse_mask(mask):
    """``None`` (the full pose), or a 6-tuple of bools from names (``"x,y,yaw"``, ``["x", "y"]``)
    or six 0/1 flags. ``ValueError`` for an unknown name or an empty mask."""
    if mask is None:
        return None
    if isinstance(mask, str):
        items = [s.strip() for s in mask.split(",") if s.strip()]
    else:
        try:
            items = list(mask)
        except TypeError:
            raise ValueError(f"mask must be task components ({', '.join(COMPONENTS)}), got {mask!r}") from None
    if len(items) == 6 and all(isinstance(v, (bool, int, np.integer, np.bool_)) and v in (0, 1) for v in items):
        flags = tuple(bool(v) for v in items)
    else:
        chosen = set()
        for item in items:
            name = ALIASES.get(str(item).strip().lower(), str(item).strip().lower())
            if name not in COMPONENTS:
                raise ValueError(f"mask: unknown task component {item!r}{did_you_mean(item, COMPONENTS)}; use "
                                 f"{', '.join(COMPONENTS)} (or roll, pitch, yaw for rx, ry, rz)")
            chosen.add(name)
        flags = tuple(c in chosen for c in COMPONENTS)
    if not any(flags):
        raise ValueError("mask: name at least one task component (x, y, z, rx, ry, rz)")
    return flags


def names(flags) -> str:
    """``"x,y,rz"`` of a mask."""
    return ",".join(c for c, f in zip(COMPONENTS, flags) if f)


@dataclass
class Reach:
    """What an arm can match of a full-pose target (:func:`full_pose_check`)."""
    moving: tuple          # components the tool moves in at all (Jacobian rows not identically zero)
    mismatched: tuple      # components it cannot change and the target differs in
    overdetermined: bool   # fewer joints than moving components: a full pose only by coincidence
    hint: str = ""

    @property
    def out_of_reach(self) -> bool:
        """The target's full pose certainly cannot be matched."""
        return bool(self.mismatched)


def full_pose_check(robot, T, tolerance) -> Reach | None:
    """``None`` when the arm moves in all six components (a 6-DoF arm or more), else a
    :class:`Reach` with the hint to show when the solve fails."""
    moving = robot.memo.get(("ik", "moving"), lambda: tuple(robot.task_rows(limit=False)))
    if len(moving) == 6:
        return None
    T0 = _reference_pose(robot)
    mismatched = [COMPONENTS[i] for i in range(3) if i not in moving and abs(T[i, 3] - T0[i, 3]) >= tolerance]
    turning = [i - 3 for i in moving if i >= 3]
    dR = T[:3, :3] @ T0[:3, :3].T            # must lie in the rotations the arm makes
    if not turning:
        if _angle(dR) >= tolerance:
            mismatched += ["rx", "ry", "rz"]
    elif len(turning) == 1:
        k = turning[0]
        e = np.eye(3)[k]
        if _angle_between(dR @ e, e) >= tolerance:     # not a rotation about axis k
            mismatched += [COMPONENTS[3 + i] for i in range(3) if i != k]
    over = robot.n < len(moving)
    reach = Reach(moving=tuple(COMPONENTS[i] for i in moving), mismatched=tuple(mismatched), overdetermined=over)
    reach.hint = _hint(robot, reach)
    return reach


def _hint(robot, reach):
    joints = f"{robot.n} joint{'s' if robot.n != 1 else ''}"
    text = f"{robot.name} has {joints} and moves its tool in {', '.join(reach.moving)} only"
    if reach.overdetermined:
        text += f", {robot.n} of them at a time"
    if reach.mismatched:
        text += f"; the target differs in {', '.join(reach.mismatched)}, which it cannot change"
    elif reach.overdetermined:
        text += "; it meets a full 6-D pose only by coincidence"
    default = ",".join(COMPONENTS[i] for i in robot.task_rows())
    text += f". Ask for what it can meet: --mask {default} (mask=\"{default}\")"
    fixed_position = [c for c in ("x", "y", "z") if c not in reach.moving]
    if len([c for c in ("x", "y", "z") if c in reach.moving]) <= robot.n and not (
            set(fixed_position) & set(reach.mismatched)) and default != "x,y,z":
        text += " or --position-only"
    return text + "."


def _angle(R) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)))


def _angle_between(a, b) -> float:
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), float(a @ b)))


def project_target(robot, T):
    """``T`` with the components the arm cannot change (a planar arm's z and tilt) replaced by the
    arm's own, the rotation by the nearest one the arm can make: the target the closed form
    solves when a mask leaves those components free. The others are unchanged."""
    moving = set(robot.task_rows(limit=False))
    T = np.array(T, dtype=float)
    T0 = _reference_pose(robot)
    for i in range(3):
        if i not in moving:
            T[i, 3] = T0[i, 3]
    turning = [i - 3 for i in moving if i >= 3]
    if not turning:
        T[:3, :3] = T0[:3, :3]
    elif len(turning) == 1:                    # the nearest rotation about the one axis k
        dR = T[:3, :3] @ T0[:3, :3].T
        k = turning[0]
        i, j = [a for a in range(3) if a != k]
        ang = np.arctan2(dR[j, i] - dR[i, j], dR[i, i] + dR[j, j])
        c, s = np.cos(ang), np.sin(ang)
        Rk = np.eye(3)
        Rk[i, i], Rk[i, j], Rk[j, i], Rk[j, j] = c, -s, s, c
        T[:3, :3] = Rk @ T0[:3, :3]
    return T


def _reference_pose(robot):
    """The tool pose at the midpoint of the limits: the value of every component the arm cannot change."""
    from .problem import midpoint
    q = midpoint(np.array(robot.lower, float), np.array(robot.upper, float))
    return np.array(robot.function("fk")(q), dtype=float)


__all__ = ["COMPONENTS", "ALIASES", "POSITION", "FULL", "parse_mask", "names", "Reach", "full_pose_check",
           "project_target"]
