"""The convention-free robot model.

Every loader (DH, modified DH, product of exponentials, URDF) produces the same
:class:`RobotModel` (as a :class:`symkin.robot.Robot`, which adds the methods): a serial chain of actuated :class:`Joint` s, each with

* ``pre``   -- a constant 4x4 transform from the previous link frame to the joint frame,
* ``twist`` -- the joint's unit twist ``[v; w]`` (linear first) in the joint frame,
* ``post``  -- a constant 4x4 transform from the moved joint frame to the link frame,

so that the pose of link ``i`` in the world is::

    T_world_i(q) = base * prod_k( pre_k * exp([twist_k] q_k) * post_k ) .

Constants are SymPy expressions (numbers, or expressions over the spec's parameters).
Nothing below this layer re-validates its input: the loaders do that once.
"""
from __future__ import annotations

import enum
import hashlib
from dataclasses import dataclass, field
from typing import Optional

import sympy as sp



class JointType(str, enum.Enum):
    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"
    SCREW = "screw"


class Convention(str, enum.Enum):
    DH = "dh"
    MDH = "mdh"
    POE = "poe"
    URDF = "urdf"


@dataclass
class Inertial:
    """Mass properties of one link, in the link frame.

    ``com`` is a 3x1 matrix, ``inertia`` the 3x3 inertia tensor about the COM in the
    axes of the link frame.
    """
    mass: sp.Expr
    com: sp.Matrix
    inertia: sp.Matrix

    @staticmethod
    def zero() -> "Inertial":
        return Inertial(sp.Integer(0), sp.zeros(3, 1), sp.zeros(3, 3))


@dataclass
class Joint:
    name: str
    type: JointType
    twist: sp.Matrix                 # 6x1 [v; w] in the joint frame
    pre: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    post: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    lower: Optional[float] = None
    upper: Optional[float] = None
    velocity_limit: Optional[float] = None
    effort_limit: Optional[float] = None
    link: Inertial = field(default_factory=Inertial.zero)
    link_name: Optional[str] = None
    motor_inertia: sp.Expr = sp.Integer(0)
    gear_ratio: sp.Expr = sp.Integer(1)
    viscous: sp.Expr = sp.Integer(0)
    coulomb: sp.Expr = sp.Integer(0)
    # the table row this joint came from (for printing: DH parameters, screw data)
    table: dict = field(default_factory=dict)

    @property
    def axis(self) -> sp.Matrix:
        """Unit rotation axis (revolute/screw) or translation axis (prismatic) in the joint frame."""
        if self.type is JointType.PRISMATIC:
            return self.twist[0:3, 0]
        return self.twist[3:6, 0]


@dataclass
class RobotModel:
    """A serial manipulator: the data every algorithm in symkin reads.

    Data only: the kinematics, dynamics and code-generation methods are those of its subclass
    :class:`symkin.robot.Robot`, which every loader returns.
    """
    name: str
    convention: Convention
    joints: list[Joint]
    base: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    tool: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    gravity: sp.Matrix = field(default_factory=lambda: sp.Matrix([0, 0, -sp.Float(9.81)]))
    parameters: dict = field(default_factory=dict)   # sp.Symbol -> value (float) or None
    source: str = ""                                 # text of the spec, for hashing
    base_link: Optional[str] = None
    tip_link: Optional[str] = None
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def lower(self) -> list[float]:
        return [(-float("inf") if j.lower is None else float(j.lower)) for j in self.joints]

    @property
    def upper(self) -> list[float]:
        return [(float("inf") if j.upper is None else float(j.upper)) for j in self.joints]

    @property
    def free_parameters(self) -> list[sp.Symbol]:
        """Parameters without a value: they stay symbolic and become inputs of CasADi functions."""
        return [s for s, v in self.parameters.items() if v is None]

    @property
    def parameter_values(self) -> dict:
        return {s: v for s, v in self.parameters.items() if v is not None}

    @property
    def spec_hash(self) -> str:
        return hashlib.sha256(self.source.encode()).hexdigest()[:16]
