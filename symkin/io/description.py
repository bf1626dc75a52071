"""A robot description as its file says it, before any modelling choice: links (bodies) with their
inertials and the joints between them (:class:`Description`).

The URDF, xacro and MJCF readers produce one; :func:`symkin.io.tree_builder.build` turns it into a
:class:`~symkin.robot.Robot` for a base, tips, locks and ``drop_below_tip``. A description is a
tree: every link but the roots has one parent joint; ``children`` keeps each link's child joints
in the order the format's reference walks them (URDF: by joint name, as urdfdom and so Pinocchio;
MJCF: document order, as MuJoCo).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import sympy as sp

from ..errors import SpecError
from ..model import Inertial

#: 1-DoF joint types (the URDF names; MJCF hinge -> revolute, slide -> prismatic)
ONE_DOF = ("revolute", "continuous", "prismatic")
#: joints with several degrees of freedom: an error on a modelled chain, locked at their neutral off it
MULTI_DOF = {"floating": "a floating joint (6 DoF)", "planar": "a planar joint (3 DoF)",
             "ball": "a ball joint (3 DoF)", "free": "a free joint (6 DoF)"}


@dataclass
class LinkDesc:
    """A link (URDF) or body (MJCF): its inertial in its own frame.

    ``problem``: see the field. ``frame``: it becomes a named frame of the robot (``robot.links``); ``leaf_tip``: as a leaf it is
    a default tip (MJCF sites are frames, not default tips; the hidden frames between the joints of
    one MuJoCo body are neither).
    """
    name: str
    inertial: Inertial = field(default_factory=Inertial.zero)
    frame: bool = True
    leaf_tip: bool = True
    #: why the inertial is not physical (a non-PSD inertia), or None: an error when the body moves with
    #: the model, a note when it cannot affect the modelled dynamics (fixed to the base, outside the model)
    problem: Optional[str] = None


@dataclass
class Mimic:
    """``q_joint = multiplier * q_master + offset``, by name (resolved by the builder)."""
    master: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass
class JointDesc:
    """A joint: ``T_parent_child(q) = origin * motion(axis, q) * post``.

    ``origin`` maps the joint frame to the parent link frame, ``axis`` (unit, 3x1) is the rotation or
    translation axis in the joint frame, ``post`` the child link frame in the moved joint frame
    (identity in URDF; MuJoCo's joint anchor makes it a translation). ``table`` is what ``symkin derive``
    prints of it (``xyz``, ``rpy``, ``axis``, ``urdf_type``).
    """
    name: str
    type: str                       # revolute | continuous | prismatic | fixed | floating | planar | ball | free
    parent: str
    child: str
    origin: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    axis: Optional[sp.Matrix] = None
    post: sp.Matrix = field(default_factory=lambda: sp.eye(4))
    lower: Optional[float] = None
    upper: Optional[float] = None
    velocity_limit: Optional[float] = None
    effort_limit: Optional[float] = None
    viscous: sp.Expr = sp.Integer(0)
    coulomb: sp.Expr = sp.Integer(0)
    armature: sp.Expr = sp.Integer(0)
    mimic: Optional[Mimic] = None
    table: dict = field(default_factory=dict)

    @property
    def moving(self) -> bool:
        return self.type != "fixed"

    @property
    def one_dof(self) -> bool:
        return self.type in ONE_DOF


@dataclass
class Description:
    """Links and joints of one description file (see the module docstring)."""
    name: str
    links: dict                      # name -> LinkDesc, in file order
    joints: dict                     # name -> JointDesc
    origin: str = "<description>"    # the file, for messages
    source: str = ""                 # its text (hashed into the robot's spec hash)
    format: str = "urdf"             # urdf | mjcf
    gravity: Optional[sp.Matrix] = None
    notes: list = field(default_factory=list)
    parent_joint: dict = field(init=False)   # child link -> joint name
    children: dict = field(init=False)       # link -> [joint names]

    def __post_init__(self):
        if not self.links:
            raise SpecError(f"{self.origin}: the description has no link")
        self.parent_joint, self.children = {}, {n: [] for n in self.links}
        for j in self.joints.values():
            for role, link in (("parent", j.parent), ("child", j.child)):
                if link not in self.links:
                    raise SpecError(f"joint {j.name!r}: <{role}> link {link!r} is not defined "
                                    f"(links: {some(self.links)})")
            if j.child in self.parent_joint:
                raise SpecError(f"link {j.child!r} has two parent joints, {self.parent_joint[j.child]!r} and "
                                f"{j.name!r}: a kinematic loop; a robot description must be a tree")
            self.parent_joint[j.child] = j.name
            self.children[j.parent].append(j.name)
        if self.format == "urdf":           # urdfdom keeps child joints in a map by name: Pinocchio's order
            for kids in self.children.values():
                kids.sort()
        self.roots = [n for n in self.links if n not in self.parent_joint]
        if not self.roots:
            raise SpecError("the joints form a loop: every link has a parent, so there is no root link")
        reached = set()
        for r in self.roots:
            reached |= set(self.subtree(r))
        cut = [n for n in self.links if n not in reached]
        if cut:
            raise SpecError(f"the joints form a loop through links {some(cut)}; a robot description must be a tree")

    # -- the tree ------------------------------------------------------------
    def subtree(self, link: str) -> list[str]:
        """Links at and below ``link``, depth first in ``children`` order."""
        out, stack = [], [link]
        while stack:
            n = stack.pop()
            out.append(n)
            stack.extend(self.joints[j].child for j in reversed(self.children[n]))
        return out

    def path(self, base: str, tip: str) -> Optional[list[str]]:
        """Joint names from ``base`` down to ``tip``; None when ``tip`` is not below ``base``."""
        joints, n = [], tip
        while n != base:
            j = self.parent_joint.get(n)
            if j is None:
                return None
            joints.append(j)
            n = self.joints[j].parent
        return joints[::-1]


def some(names, k=8) -> str:
    """``'a', 'b', ... (12 in all)``: a few names for a message."""
    names = list(names)
    shown = ", ".join(repr(n) for n in names[:k])
    return shown + (f", ... ({len(names)} in all)" if len(names) > k else "")
