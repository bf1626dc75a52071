"""A robot's constants converted into one engine (:class:`Chain`), and the frame choices."""
from __future__ import annotations

from .. import joints as multidof
from ..model import Inertial

from dataclasses import dataclass, field

import sympy as sp

from ..choices import Choice
from ..engines import Engine
from ..errors import SpecError
from ..sympy_helpers import as_expr
from ..suggest import did_you_mean


class Frame(Choice):
    BASE = "base"
    SPACE = "space"
    BODY = "body"

    @classmethod
    def what(cls):
        return "Jacobian frame"

    def describe(self) -> str:
        """What the Jacobian in this frame is, with Pinocchio's name for it."""
        return {"base": "velocity of the frame's origin and angular velocity, in world (base) axes, rows [v; w] "
                        "(Spong's geometric Jacobian; Pinocchio LOCAL_WORLD_ALIGNED)",
                "space": "the spatial Jacobian of the product of exponentials, rows [v; w] (Pinocchio WORLD)",
                "body": "the body Jacobian, expressed in the frame itself, rows [v; w] (Pinocchio LOCAL)"}[self.value]


class EulerConvention(Choice):
    ZYZ = "zyz"
    RPY = "rpy"

    @classmethod
    def what(cls):
        return "Euler-angle convention"


@dataclass
class ChainLink:
    mass: object
    com: object       # 3x1 in the link frame
    inertia: object   # 3x3 about the COM, link axes


@dataclass
class Chain:
    """A robot's constants in one engine (see :func:`compile_chain`): a tree of ``nb`` bodies (moving
    joints, depth first) driven by ``n`` coordinates.

    Body ``i`` hangs from body ``parent[i]`` (``-1``: the base) and moves with the joint value
    ``mult[i] * q[coord[i]] + offset[i]`` (``mult = 1, offset = 0`` but for mimic joints). ``frames``
    maps every named frame to ``(body, offset)``; ``tips`` are the tool frames, ``tool`` the offset of
    the first tip (a serial chain's tool).
    """
    E: Engine
    n: int
    types: list
    pre: list
    twist: list
    post: list
    base: object
    tool: object
    gravity: object
    links: list
    motor_inertia: list
    gear_ratio: list
    viscous: list
    coulomb: list
    coulomb_negative: list = field(default_factory=list)   # None where symmetric
    friction_offset: list = field(default_factory=list)
    parent: list = field(default_factory=list)
    coord: list = field(default_factory=list)
    mult: list = field(default_factory=list)
    offset: list = field(default_factory=list)
    frames: dict = field(default_factory=dict)
    tips: list = field(default_factory=list)
    support: list = field(default_factory=list)             # support[i]: the bodies from the base to i
    # joints of several DoF (symkin.joints) are ``nv`` bodies in a row, one velocity coordinate each:
    # the first carries the joint's whole motion (from ``nq`` entries of q at ``qcoord``), the others
    # none; all share the joint's child frame, where the columns of S are constant, and the joint's
    # drive (motor inertia, gear ratio, friction: per velocity coordinate, the same on each)
    qcoord: list = field(default_factory=list)              # per body: index into q (multi-DoF: the slice start)
    multi: list = field(default_factory=list)               # per body: None, or (JointType, member, nq)
    nq: int = 0
    body_of_joint: list = field(default_factory=list)       # model joint index -> its last body
    driven: list = field(default_factory=list)              # per body: its joint has drive parameters (Joint.has_drive)
    #: :func:`symkin.kinematics.forward.body_poses` of a CasADi chain at its symbols, built once: every
    #: frame function (fk, the Jacobians, J-dot of each link) starts from the same SX poses
    sx_poses: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self):
        if not self.qcoord:
            self.qcoord = list(self.coord)
        if not self.multi:
            self.multi = [None] * len(self.types)
        if not self.nq:
            self.nq = self.n
        if not self.body_of_joint:
            self.body_of_joint = list(range(len(self.types)))
        if not self.driven:
            self.driven = [m is None for m in self.mult]

    @property
    def nb(self) -> int:
        """The number of bodies (moving joints, mimic joints included)."""
        return len(self.types)

    @property
    def mimic(self) -> bool:
        return any(not self.plain(i) for i in range(self.nb))

    def plain(self, i: int) -> bool:
        """Body ``i`` moves with its own coordinate (no mimic)."""
        return self.mult[i] is None

    @property
    def multi_dof(self) -> bool:
        return any(m is not None for m in self.multi)

    def body_values(self, q):
        """The joint value of every body from the configuration ``q`` (a list, or an engine column): a
        number, for the first body of a multi-DoF joint the list of its ``nq`` entries, ``None`` for the others."""
        out = []
        for i in range(self.nb):
            m, k = self.multi[i], self.qcoord[i]
            if m is not None:
                out.append([q[k + r] for r in range(m[2])] if m[1] == 0 else None)
            else:
                out.append(q[k] if self.plain(i) else self.mult[i] * q[k] + self.offset[i])
        return out

    def q_rate(self, q, v):
        """``dq/dt`` (an nq x 1 engine column) of the configuration ``q`` moving with the velocity ``v``:
        ``v`` itself without multi-DoF joints, else ``T(q) v`` (:func:`symkin.joints.tangent_map`)."""
        E = self.E
        if not self.multi_dof:
            return E.column([v[k] for k in range(self.n)])
        out = [None] * self.nq
        for i in range(self.nb):
            m, k = self.multi[i], self.qcoord[i]
            if m is None:
                if self.plain(i):
                    out[k] = v[self.coord[i]]
            elif m[1] == 0:
                T = multidof.tangent_map(E, m[0], [q[k + r] for r in range(m[2])])
                vs = [v[self.coord[i] + c] for c in range(len(T[0]))]
                for r, row in enumerate(T):
                    out[k + r] = sum((x * y for x, y in zip(row, vs)), 0)
        return E.column(out)

    def along(self, expr, q, v):
        """``d expr / dt`` of an expression of ``q`` as ``q`` moves with velocity ``v`` (the
        derivative in the tangent space, contracted with ``v``)."""
        E = self.E
        r, c = E.shape(expr)
        flat = E.column([expr[i, j] for i in range(r) for j in range(c)])
        d = E.jacobian(flat, q) @ self.q_rate(q, v)
        return E.matrix([[d[i * c + j, 0] for j in range(c)] for i in range(r)])

    def body_rates(self, qd):
        """The joint rate of every body from the coordinate rates ``qd`` (mimic: ``mult * qd_master``)."""
        return [qd[self.coord[i]] if self.plain(i) else self.mult[i] * qd[self.coord[i]] for i in range(self.nb)]

    def coordinate_body(self, k: int) -> int:
        """The body whose own joint is coordinate ``k``."""
        for i in range(self.nb):
            if self.coord[i] == k and self.plain(i):
                return i
        raise IndexError(k)

    def frame(self, name=None):
        """``(body, offset)`` of a named frame; ``None``: the single tip."""
        if name is None:
            if len(self.tips) != 1:
                raise ValueError(f"the robot has {len(self.tips)} tips ({', '.join(self.tips)}); name a link")
            name = self.tips[0]
        try:
            return self.frames[name]
        except KeyError:
            raise ValueError(f"no link {name!r}{did_you_mean(name, self.frames)} "
                             f"(links: {', '.join(list(self.frames)[:12])})") from None


def compile_chain(robot, E: Engine, symbols: dict | None = None, numeric: bool = False) -> Chain:
    """Convert the robot's SymPy constants into engine ``E``.

    ``symbols`` maps SymPy parameter symbols to engine values (CasADi); with
    ``numeric=True`` the spec's parameter values are substituted first (SymPy then
    keeps only the parameters without a value symbolic).
    """
    subs = robot.parameter_values if (numeric or not E.keeps_parameters) else {}
    reps = {s: sp.Float(v) for s, v in subs.items()}

    def conv(x, where):
        x = as_expr(x) if not isinstance(x, sp.MatrixBase) else x
        if subs:
            # only where a parameter with a value occurs (most constants are numbers), and with xreplace: the
            # values are numbers, so it gives subs's expression (the same tree) without subs's sympify and sort
            # of the whole table on every call
            orig, x = x, (x.xreplace(reps) if not x.free_symbols.isdisjoint(subs) else x)
            _check_real(orig, x, where, subs)
        return E.const(x, symbols)

    js, coord, qcoord, parent, multi, last, src = _expand(robot)
    support = []
    for i in range(len(js)):
        support.append((support[parent[i]] if parent[i] >= 0 else []) + [i])
    frames = {lk.name: (lk.joint if lk.joint < 0 else last[lk.joint], conv(lk.offset, f"link {lk.name!r}"))
              for lk in robot.links}
    tool = frames[robot.tips[0]][1] if robot.tips else conv(robot.tool, "tool")
    return Chain(
        E=E, n=robot.n, nq=robot.nq, qcoord=qcoord, multi=multi, body_of_joint=last, types=[j.type for j in js],
        pre=[conv(j.pre, f"joint {j.name!r}") for j in js], twist=[conv(j.twist, f"joint {j.name!r}") for j in js],
        post=[conv(j.post, f"joint {j.name!r}") for j in js],
        base=conv(robot.base, "base"), tool=tool, gravity=conv(robot.gravity, "gravity"),
        links=[ChainLink(conv(j.link.mass, f"link of joint {j.name!r}"), conv(j.link.com, f"link of joint {j.name!r}"),
                         conv(j.link.inertia, f"link of joint {j.name!r}")) for j in js],
        motor_inertia=[conv(j.motor_inertia, f"motor of joint {j.name!r}") for j in js],
        gear_ratio=[conv(j.gear_ratio, f"motor of joint {j.name!r}") for j in js],
        viscous=[conv(j.viscous, f"friction of joint {j.name!r}") for j in js],
        coulomb=[conv(j.coulomb, f"friction of joint {j.name!r}") for j in js],
        coulomb_negative=[None if j.coulomb_negative is None else conv(j.coulomb_negative, f"friction of joint {j.name!r}")
                          for j in js],
        friction_offset=[conv(j.friction_offset, f"friction of joint {j.name!r}") for j in js],
        parent=parent, coord=coord,
        mult=[None if j.mimic is None else conv(j.mimic.multiplier, f"mimic of joint {j.name!r}") for j in js],
        offset=[None if j.mimic is None else conv(j.mimic.offset, f"mimic of joint {j.name!r}") for j in js],
        frames=frames, tips=list(robot.tips), support=support, driven=[robot.joints[k].has_drive for k in src],
    )


def _expand(robot):
    """The bodies of the robot's joints: a 1-DoF joint is one body, a joint of ``nv`` DoF ``nv`` bodies
    (see :class:`Chain`). Returns ``(joints, v index, q index, parent, multi, last body of each joint,
    joint of each body)``; for a robot of 1-DoF joints, the joints themselves."""
    import dataclasses
    js = robot.joints
    if not any(j.multi_dof for j in js):
        coord = robot.coordinate_of
        return js, coord, list(coord), [j.parent for j in js], [None] * len(js), list(range(len(js))), \
            list(range(len(js)))
    bodies, vco, qco, parent, multi, last, src = [], [], [], [], [], [], []
    vi = qi = 0
    own_v, own_q = {}, {}
    for idx, j in enumerate(js):          # a mimic joint may come before its master
        if j.mimic is None:
            own_v[idx], own_q[idx] = vi, qi
            vi, qi = vi + j.nv, qi + j.nq
    vi = qi = 0
    for idx, j in enumerate(js):
        p = -1 if j.parent < 0 else last[j.parent]
        if j.mimic is not None:
            m = j.mimic.master
            bodies.append(j)
            vco.append(own_v[m])
            qco.append(own_q[m])
            parent.append(p)
            multi.append(None)
        elif not j.multi_dof:
            bodies.append(j)
            vco.append(vi)
            qco.append(qi)
            parent.append(p)
            multi.append(None)
            vi, qi = vi + 1, qi + 1
        else:
            cols = multidof.motion_subspace(j.type)
            nv = len(cols)
            for k, S in enumerate(cols):
                # every member keeps the joint's drive (motor inertia, friction): each velocity coordinate
                # of the joint gets it, as MuJoCo gives every dof of a free or ball joint its armature and damping
                b = dataclasses.replace(
                    j, twist=S, pre=j.pre if k == 0 else sp.eye(4), post=j.post if k == nv - 1 else sp.eye(4),
                    link=j.link if k == nv - 1 else Inertial.zero())
                bodies.append(b)
                vco.append(vi + k)
                qco.append(qi if k == 0 else None)
                parent.append(p if k == 0 else len(bodies) - 2)
                multi.append((j.type, k, j.nq))
            vi, qi = vi + nv, qi + j.nq
        last.append(len(bodies) - 1)
        src.extend([idx] * (len(bodies) - len(src)))
    return bodies, vco, qco, parent, multi, last, src


def _check_real(orig, x, where, subs):
    """A constant whose parameters have values must come out a real, finite number."""
    pairs = zip(orig, x) if isinstance(x, sp.MatrixBase) else [(orig, x)]
    for o, e in pairs:
        if not e.is_number or e.is_extended_real and e.is_finite:
            continue
        z = complex(e) if not e.has(sp.zoo, sp.nan, sp.oo, -sp.oo) else complex("nan")
        if z.imag == 0 and abs(z.real) < float("inf"):
            continue
        used = ", ".join(f"{k} = {float(subs[k]):g}" for k in sorted(o.free_symbols & set(subs), key=str))
        raise SpecError(f"{where}: {o} is {e} with {used}, not a real finite number")
