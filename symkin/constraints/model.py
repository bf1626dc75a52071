"""Holonomic constraints between two frames of a robot (or a frame and the world): the data.

A :class:`Constraint` closes a kinematic loop or holds a frame on the environment:

* ``point`` -- the point ``a_offset`` on frame ``a`` coincides with the point ``b_offset`` on frame ``b``
  (a spherical closure; rows ``x, y, z`` of ``p_a - p_b`` in world axes);
* ``pose``  -- the frames ``a * a_offset`` and ``b * b_offset`` coincide (a weld; rows ``x, y, z, rx, ry,
  rz``: the position difference and the rotation ``R_b vee(skew(R_b^T R_a))`` in world axes);
* ``joint`` -- ``q_a = c0 + c1 q_b + c2 q_b^2 + ...`` (MuJoCo's joint equality; ``b = None``: ``q_a = c0``).

``b = None`` is the world: ``b_offset`` is then a pose in world coordinates. ``axes`` keeps some of
the rows (``[0, 1]``: ``x, y`` of a planar loop). The model lists them in ``robot.constraints``; the
rows of all constraints, in order, are the rows of ``phi``, ``Phi_q``, ``gamma`` and ``lambda``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import sympy as sp

TYPES = ("point", "pose", "joint")
AXES = {"point": ("x", "y", "z"), "pose": ("x", "y", "z", "rx", "ry", "rz"), "joint": ("q",)}
WORLD = "world"


@dataclass
class Constraint:
    name: str
    type: str
    a: str
    b: Optional[str] = None                                   # None: the world
    a_offset: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    b_offset: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    axes: tuple = ()                                          # the rows kept (indices into AXES[type]); () = all
    polynomial: tuple = ()                                    # joint: c0, c1, ...
    origin: str = "spec"                                      # spec | mjcf | contact

    def __post_init__(self):
        if not self.axes:
            self.axes = tuple(range(len(AXES[self.type])))

    @property
    def rows(self) -> int:
        return len(self.axes)

    def row_names(self) -> list[str]:
        if self.type == "joint":
            return [self.name]
        return [f"{self.name}.{AXES[self.type][k]}" for k in self.axes]

    def describe(self) -> str:
        if self.type == "joint":
            x = sp.Symbol(self.b or "_")
            rhs = sum((sp.nsimplify(c) if sp.sympify(c).is_number else c) * x ** k for k, c in enumerate(self.polynomial))
            return f"{self.name}: joint {self.a} = {rhs}"
        where = "the world" if self.b is None else f"frame {self.b!r}"
        axes = "" if len(self.axes) == len(AXES[self.type]) else f" (rows {', '.join(AXES[self.type][k] for k in self.axes)})"
        return f"{self.name}: {self.type} of frame {self.a!r} on {where}{axes}"


def row_names(constraints) -> list[str]:
    return [r for c in constraints for r in c.row_names()]


def row_count(constraints) -> int:
    return sum(c.rows for c in constraints)
