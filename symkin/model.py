"""The convention-free robot model: data only.

Every loader (DH, modified DH, product of exponentials, URDF, MJCF) produces the same
:class:`RobotModel` (as a :class:`symkin.robot.Robot`, which adds the methods): a fixed-base tree
of moving :class:`Joint` s in depth-first order (a serial chain is the tree whose every joint's
parent is the one before it), each with

* ``parent`` -- the index of the joint whose link carries it (``-1``: the base);
* ``pre``    -- a constant 4x4 transform from the parent's link frame to the joint frame;
* ``twist``  -- the joint's unit twist ``[v; w]`` (linear first) in the joint frame;
* ``post``   -- a constant 4x4 transform from the moved joint frame to the link frame;

so that the pose of link ``i`` in the world is::

    T_world_i(q) = T_world_parent(i)(q) * pre_i * exp([twist_i] q_i) * post_i ,   T_world_(-1) = base .

A joint with ``mimic`` is not a coordinate of its own: it moves as ``multiplier * q_master + offset``,
so ``n`` (the number of coordinates) counts the joints without ``mimic``. Named frames
(:class:`Link`) sit at constant offsets on the moving links (or on the base); ``tips`` names the
tool frames. Constants are SymPy expressions (numbers, or expressions over the spec's
parameters). Nothing below this layer re-validates its input: the loaders do that once.
"""
from __future__ import annotations

import enum
import hashlib
from dataclasses import dataclass, field
from typing import Optional

import sympy as sp

from .suggest import did_you_mean



class JointType(str, enum.Enum):
    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"
    SCREW = "screw"
    FREE = "free"              # free-flyer: q = [x, y, z, qx, qy, qz, qw], v = [v; w] in the body frame
    SPHERICAL = "spherical"    # ball: q = [qx, qy, qz, qw], v = w in the body frame
    PLANAR = "planar"          # q = [x, y, cos t, sin t], v = [vx, vy, wz] in the body frame


#: ``(nq, nv)`` of every joint type (1-DoF joints: ``(1, 1)``); see :mod:`symkin.joints`
JOINT_DIMENSIONS = {JointType.FREE: (7, 6), JointType.SPHERICAL: (4, 3), JointType.PLANAR: (4, 3)}


def configuration_bounds(kind: JointType, sign: int) -> list[float]:
    """Bounds of the ``nq`` entries: positions unbounded, quaternion and ``cos, sin`` within [-1, 1]."""
    inf = sign * float("inf")
    return {JointType.FREE: [inf] * 3 + [float(sign)] * 4, JointType.SPHERICAL: [float(sign)] * 4,
            JointType.PLANAR: [inf] * 2 + [float(sign)] * 2}[kind]


class Convention(str, enum.Enum):
    DH = "dh"
    MDH = "mdh"
    POE = "poe"
    URDF = "urdf"
    MJCF = "mjcf"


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
class Mimic:
    """``q_joint = multiplier * q_master + offset``; ``master`` is the index of a joint without mimic."""
    master: int
    multiplier: sp.Expr = sp.Integer(1)
    offset: sp.Expr = sp.Integer(0)


@dataclass
class Link:
    """A named frame at a constant ``offset`` (4x4) from the link frame of joint ``joint``
    (``-1``: from the world frame, i.e. fixed to the base)."""
    name: str
    joint: int
    offset: sp.Matrix = field(default_factory=lambda: sp.eye(4))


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
    coulomb: sp.Expr = sp.Integer(0)            # Coulomb friction for qd > 0 (and qd < 0 unless coulomb_negative)
    coulomb_negative: Optional[sp.Expr] = None  # its magnitude for qd < 0, when it differs (asymmetric)
    friction_offset: sp.Expr = sp.Integer(0)    # a constant torque (force) offset, always present
    parent: Optional[int] = None     # index of the parent joint (-1: the base); None: the previous joint
    mimic: Optional[Mimic] = None
    # the table row this joint came from (for printing: DH parameters, screw data)
    table: dict = field(default_factory=dict)

    @property
    def has_friction(self) -> bool:
        return any(x is not None and x != 0 for x in (self.viscous, self.coulomb, self.coulomb_negative,
                                                       self.friction_offset))

    @property
    def has_drive(self) -> bool:
        """Whether the joint has drive parameters (``Ia, fv, fc, off`` in the regressor): every 1-DoF joint
        that is a coordinate; a multi-DoF joint only when its description gives it a motor inertia or
        friction (MJCF ``armature``, ``damping``, ``frictionloss``: a free-flyer of a URDF has none)."""
        if self.mimic is not None:
            return False
        return not self.multi_dof or self.motor_inertia != 0 or self.has_friction

    @property
    def nq(self) -> int:
        """The size of this joint's configuration (7 free-flyer, 4 spherical and planar, else 1)."""
        return JOINT_DIMENSIONS.get(self.type, (1, 1))[0]

    @property
    def nv(self) -> int:
        """The size of this joint's velocity (6 free-flyer, 3 spherical and planar, else 1)."""
        return JOINT_DIMENSIONS.get(self.type, (1, 1))[1]

    @property
    def multi_dof(self) -> bool:
        return self.type in JOINT_DIMENSIONS

    @property
    def axis(self) -> sp.Matrix:
        """Unit rotation axis (revolute/screw) or translation axis (prismatic) in the joint frame."""
        if self.type is JointType.PRISMATIC:
            return self.twist[0:3, 0]
        return self.twist[3:6, 0]


MEMO_NAMESPACES = frozenset({"symbols", "kinematics", "dynamics", "functions", "numeric", "ik", "printing",
                             "identification", "codegen"})


class Memo:
    """What has been computed from one robot, under namespaced keys ``(namespace, ...)``.

    Every copy of a robot (:func:`copy.copy`, ``with_parameters``, ``without_friction``, an export
    under another name) starts with a fresh memo, so no result of one model is ever served for another.
    One idiom reads and fills it: ``robot.memo.get(key, compute)`` (there is no ``memo[key]``). The
    memos of one computation (a derivation, a Lagrangian) are ``Memo(namespaces=None)``: any key.
    """

    def __init__(self, namespaces=MEMO_NAMESPACES):
        self._values = {}
        self._namespaces = namespaces

    def _check(self, key):
        if self._namespaces is not None and not (isinstance(key, tuple) and key and key[0] in self._namespaces):
            raise KeyError(f"memo keys are tuples (namespace, ...) with a namespace in {sorted(self._namespaces)}; "
                           f"got {key!r}")

    def get(self, key: tuple, compute):
        """The value under ``key``, computed by ``compute()`` on first use."""
        self._check(key)
        if key not in self._values:
            self._values[key] = compute()
        return self._values[key]

    def __contains__(self, key) -> bool:
        """Whether ``key`` has been computed (a question only: values are read and stored by :meth:`get`)."""
        return key in self._values

    def __len__(self) -> int:
        return len(self._values)


@dataclass
class RobotModel:
    """A fixed-base robot (a serial chain or a tree): the data every algorithm in symkin reads.

    Data only: the kinematics, dynamics and code-generation methods are those of its subclass
    :class:`symkin.robot.Robot`, which every loader returns. ``tool`` is the offset of the tool frame
    on the last joint's link for a serial chain; trees (and URDFs) give ``links`` and ``tips`` instead.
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
    links: list = field(default_factory=list)        # [Link]: every named frame (default: link1..n, tool)
    tips: list = field(default_factory=list)         # names of the tool frames (default: the last link's tool)
    notes: list = field(default_factory=list)        # what the loader decided (locked joints, ...), for headers
    constraints: list = field(default_factory=list)  # [symkin.constraints.Constraint]: closed loops, contacts
    actuated: list = field(default_factory=list)     # names of the independent (actuated) coordinates; [] = automatic
    gravity_compensation: list = field(default_factory=list)  # [(frame, point, c m)]: MJCF gravcomp (dynamics.gravcomp)
    locked: dict = field(default_factory=dict)       # description files: locked joint name -> its value
    configurations: dict = field(default_factory=dict)  # named configurations (SRDF group states): name -> q (nq)
    semantics: Optional[object] = None               # the SRDF read (symkin.io.srdf.Semantics), or None
    memo: Memo = field(default_factory=Memo, repr=False, compare=False)

    def __post_init__(self):
        for i, j in enumerate(self.joints):
            if j.parent is None:
                j.parent = i - 1
            if not -1 <= j.parent < i:
                raise ValueError(f"joint {j.name!r}: its parent must come before it (parent {j.parent}, index {i})")
            if j.mimic is not None and not (0 <= j.mimic.master < len(self.joints)
                                            and self.joints[j.mimic.master].mimic is None):
                raise ValueError(f"joint {j.name!r}: a mimic joint follows a joint that is not a mimic joint")
        if not self.links:
            self.links = [Link(j.link_name or f"link{i + 1}", i) for i, j in enumerate(self.joints)]
            self.links.append(Link("tool", len(self.joints) - 1, self.tool))
            self.tips = ["tool"]
        elif not self.tips:
            raise ValueError("a robot with named links needs its tips")

    def __copy__(self):
        """A shallow copy with a fresh :class:`Memo` (the copy may be renamed or changed)."""
        cls = self.__class__
        new = cls.__new__(cls)
        new.__dict__.update(self.__dict__)
        new.memo = Memo()
        return new

    @property
    def _cache(self):           # the memo under its first-release name (symkin 0.1 code and plug-ins)
        return self.memo

    # -- coordinates -------------------------------------------------------------
    @property
    def coordinates(self) -> list[Joint]:
        """The joints that are coordinates (no ``mimic``), in order: ``q`` has one entry per joint here."""
        return [j for j in self.joints if j.mimic is None]

    @property
    def n(self) -> int:
        """The number of velocity coordinates ``nv`` (the size of ``qd``, ``tau``, ``M``): the actuated
        joints of a fixed-base robot (mimic joints follow their master), plus 6 for a free base."""
        return sum(j.nv for j in self.joints if j.mimic is None)

    @property
    def nq(self) -> int:
        """The size of the configuration ``q`` (a free-flyer takes 7 entries for its 6 DoF, a
        spherical or planar joint 4 for 3); ``nq = nv = n`` without multi-DoF joints."""
        return sum(j.nq for j in self.joints if j.mimic is None)

    @property
    def nv(self) -> int:
        """The size of the velocity ``v`` (= ``n``)."""
        return self.n

    @property
    def multi_dof(self) -> bool:
        """True when a joint has several DoF (free-flyer, spherical, planar): ``q`` lives on a Lie group."""
        return any(j.multi_dof for j in self.joints)

    def multi_dof_refusal(self, what: str) -> str:
        """The message of a tool made for 1-DoF joints refusing this robot: ``'NAME has multi-DoF joints
        (nq = .., nv = ..): ' + what``."""
        return f"{self.name} has multi-DoF joints (nq = {self.nq}, nv = {self.nv}): {what}"

    @property
    def floating(self) -> bool:
        """True for a free-flying base (the first joint is a free-flyer)."""
        return bool(self.joints) and self.joints[0].type is JointType.FREE

    @property
    def coordinate_of(self) -> list[int]:
        """For every joint (body), the index of the coordinate that moves it (its own, or its master's)."""
        index, out = {}, []
        for i, j in enumerate(self.joints):
            if j.mimic is None:
                index[i] = len(index)
        for i, j in enumerate(self.joints):
            out.append(index[i] if j.mimic is None else index[j.mimic.master])
        return out

    @property
    def is_chain(self) -> bool:
        """True for a serial chain: every joint's parent is the joint before it."""
        return all(j.parent == i - 1 for i, j in enumerate(self.joints))

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.coordinates]

    @property
    def lower(self) -> list[float]:
        """Lower bounds of ``q`` (nq entries; a multi-DoF joint's entries are unbounded, its
        quaternion components within [-1, 1] as Pinocchio's ``lowerPositionLimit``)."""
        return self._bounds(-1)

    @property
    def upper(self) -> list[float]:
        return self._bounds(1)

    def _bounds(self, sign):
        out = []
        for j in self.coordinates:
            if j.multi_dof:
                out.extend(configuration_bounds(j.type, sign))
            else:
                lim = j.lower if sign < 0 else j.upper
                out.append(sign * float("inf") if lim is None else float(lim))
        return out

    # -- frames --------------------------------------------------------------------
    @property
    def link_names(self) -> list[str]:
        return [lk.name for lk in self.links]

    def link(self, name: str | None = None) -> Link:
        """The named frame ``name``; ``None`` means the single tip (an error listing the tips if several)."""
        if name is None:
            if len(self.tips) != 1:
                from .suggest import suggest_tool
                best, why = suggest_tool(self)
                hint = f"; the tool frame is probably {best!r} ({why})" if best else ""
                raise ValueError(f"{self.name} has {len(self.tips)} tips ({', '.join(self.tips)}); "
                                 f"name one with link=... (--link NAME){hint}")
            name = self.tips[0]
        for lk in self.links:
            if lk.name == name:
                return lk
        shown = ", ".join(self.link_names[:12]) + (", ..." if len(self.links) > 12 else "")
        raise ValueError(f"{self.name} has no link {name!r}{did_you_mean(name, self.link_names)} (links: {shown})")

    def ancestors(self, i: int) -> list[int]:
        """The joints from the base to joint ``i`` (inclusive), base first; ``[]`` for ``i = -1``."""
        out = []
        while i >= 0:
            out.append(i)
            i = self.joints[i].parent
        return out[::-1]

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
