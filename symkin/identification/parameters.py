"""The standard dynamic parameters of a robot, in the order the regressor's columns have them.

Per moving body (joint ``j`` of ``robot.joints``, 1-based suffix) the ten inertial parameters of its
link, **at the link frame origin, in link-frame axes** (Khalil & Dombre's convention)::

    m_j, mx_j, my_j, mz_j, Ixx_j, Ixy_j, Ixz_j, Iyy_j, Iyz_j, Izz_j

with ``(mx, my, mz) = m c`` the first moments (``c`` the centre of mass in the link frame) and
``I = I_c + m (c^T c 1 - c c^T)`` the inertia tensor about the link frame's *origin* (``I_c`` about
the centre of mass), ``Ixy`` the tensor's off-diagonal entry (not its negative); then, for a joint
that is a coordinate (not a mimic joint), its drive::

    Ia_j = r^2 Jm,  fv_j (viscous),  fc_j (Coulomb, the sign(qd) column),  off_j (a constant offset)

A joint of several DoF (free-flyer, spherical, planar) has these four only when its description gives
it a motor inertia or friction (MJCF ``armature``, ``damping``, ``frictionloss``; :attr:`Joint.has_drive`):
then they are identified parameters, one of each shared by the joint's ``nv`` velocity coordinates
(their columns hold ``qdd_k, qd_k, sign(qd_k), 1`` in each of its rows ``k``), as the model gives every
dof the same values. A free-flyer without them (a URDF's, ``--floating-base``) has no drive columns, so
the rigid-body base parameters are those of Pinocchio's regressor.

A joint with asymmetric Coulomb friction (``fc+`` for ``qd > 0``, ``fc-`` for ``qd < 0``) maps to
``fc = (fc+ + fc-)/2`` and ``off = offset + (fc+ - fc-)/2``: exact whenever the joint moves (the
friction model has no Coulomb term at ``qd = 0`` exactly, the offset column has).

Pinocchio's ``computeJointTorqueRegressor`` orders a body's ten as ``m, mc, Ixx, Ixy, Iyy, Ixz, Iyz,
Izz`` at the joint frame (for a URDF the same frame); :data:`PINOCCHIO_ORDER` maps it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..dynamics.friction import reflected_inertia

BODY = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
DRIVE = ("Ia", "fv", "fc", "off")
#: Pinocchio's dynamic parameters ``m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz`` -> ours
PINOCCHIO_ORDER = (0, 1, 2, 3, 4, 5, 7, 6, 8, 9)
#: (row, column) of each inertia parameter in the 3x3 tensor
_TENSOR = {"Ixx": (0, 0), "Ixy": (0, 1), "Ixz": (0, 2), "Iyy": (1, 1), "Iyz": (1, 2), "Izz": (2, 2)}


@dataclass(frozen=True)
class Layout:
    """Where each parameter sits among the regressor's columns.

    ``body[i]``: the ten column indices of body ``i``; ``drive[k]``: the four (``Ia, fv, fc, off``) of
    coordinate ``k``; ``names``: every column's name.
    """
    names: tuple
    body: tuple
    drive: tuple

    @property
    def size(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no standard parameter {name!r}") from None


def layout(robot) -> Layout:
    """The column layout of ``robot`` (a :class:`~symkin.robot.Robot`)."""
    return robot.memo.get(("identification", "layout"), lambda: _layout(robot))


def _layout(robot) -> Layout:
    names, body, drive = [], [], [None] * len(robot.coordinates)
    coord = robot.coordinate_of
    for i, j in enumerate(robot.joints):
        body.append(tuple(range(len(names), len(names) + len(BODY))))
        names += [f"{p}_{i + 1}" for p in BODY]
        if j.has_drive:                # a multi-DoF joint only with a motor inertia or friction (a free-flyer: none)
            drive[coord[i]] = tuple(range(len(names), len(names) + len(DRIVE)))
            names += [f"{p}_{i + 1}" for p in DRIVE]
        elif j.mimic is None:
            drive[coord[i]] = ()
    return Layout(tuple(names), tuple(body), tuple(drive))


def symbols(robot) -> list:
    """One real SymPy symbol per standard parameter (``m_1``, ..., ``off_n``), in column order: a
    :class:`symkin.symbols.RobotSymbol` of role ``standard``, never equal to a spec parameter or a joint
    symbol of the same name (a parameter named ``m_1`` stays itself)."""
    from ..symbols import STANDARD, RobotSymbol
    return robot.memo.get(("identification", "symbols"),
                          lambda: [RobotSymbol(nm, STANDARD, k) for k, nm in enumerate(layout(robot).names)])


def inertial_vector(mass, com, inertia) -> list:
    """``[m, mx, my, mz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`` of a link given by its mass, its COM ``com``
    (3x1) and its inertia about the COM ``inertia`` (3x3), all in one frame; SymPy or NumPy."""
    if isinstance(com, sp.MatrixBase) or isinstance(mass, sp.Basic):
        c, Ic = sp.Matrix(com), sp.Matrix(inertia)
        Io = Ic + mass * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T)
        Io = Io.applyfunc(sp.expand)
        h = [sp.expand(mass * c[k]) for k in range(3)]
    else:
        c, Ic = np.asarray(com, float).reshape(3), np.asarray(inertia, float).reshape(3, 3)
        Io = Ic + mass * (c @ c * np.eye(3) - np.outer(c, c))
        h = list(mass * c)
    return [mass] + h + [Io[r, s] for r, s in _TENSOR.values()]


def tensor(phi) -> np.ndarray:
    """The 3x3 inertia about the frame origin from a ten-vector (NumPy)."""
    I = np.zeros((3, 3))
    for k, (r, s) in enumerate(_TENSOR.values()):
        I[r, s] = I[s, r] = phi[4 + k]
    return I


def to_inertial(phi) -> tuple:
    """``(mass, com, inertia about the COM)`` of a ten-vector (NumPy; ``mass > 0``)."""
    m = float(phi[0])
    c = np.asarray(phi[1:4], float) / m
    Ic = tensor(phi) - m * (c @ c * np.eye(3) - np.outer(c, c))
    return m, c, (Ic + Ic.T) / 2


def pseudo_inertia(phi) -> np.ndarray:
    """The 4x4 pseudo-inertia ``J = [[Sigma, h], [h^T, m]]``, ``Sigma = tr(I)/2 1 - I`` (the second
    moment of the mass distribution): physically consistent iff ``J`` is positive definite
    (Wensing, Kim & Slotine 2017); equivalent to ``m > 0`` and ``I_c`` satisfying the triangle
    inequalities."""
    I = tensor(phi)
    J = np.zeros((4, 4))
    J[:3, :3] = np.trace(I) / 2 * np.eye(3) - I
    J[:3, 3] = J[3, :3] = phi[1:4]
    J[3, 3] = phi[0]
    return J


def from_pseudo_inertia(J) -> list:
    """The ten-vector of a pseudo-inertia (inverse of :func:`pseudo_inertia`; any engine's 4x4)."""
    tr = J[0, 0] + J[1, 1] + J[2, 2]
    I = [[(tr - J[r, r]) if r == s else -J[r, s] for s in range(3)] for r in range(3)]
    return [J[3, 3], J[0, 3], J[1, 3], J[2, 3]] + [I[r][s] for r, s in _TENSOR.values()]


def standard_values(robot, numeric=False) -> list:
    """The robot's standard parameters (SymPy: numbers, or expressions over the spec's parameters),
    in column order; ``numeric=True`` substitutes the spec's parameter values."""
    def run():
        subs = robot.parameter_values if numeric else {}

        def val(x):
            x = sp.sympify(x, strict=True)        # model values, never text
            return x.subs(subs) if subs else x
        chain = robot.chain(numeric)
        ia = reflected_inertia(chain)          # per velocity coordinate
        vstart = np.cumsum([0] + [c.nv for c in robot.coordinates])
        out = []
        for i, j in enumerate(robot.joints):
            L = j.link
            out += [sp.expand(v) for v in inertial_vector(val(L.mass), L.com.subs(subs) if subs else L.com,
                                                           L.inertia.subs(subs) if subs else L.inertia)]
            if j.has_drive:
                k = robot.coordinate_of[i]
                cp, cn = val(j.coulomb), j.coulomb_negative
                off = val(j.friction_offset)
                if cn is None:
                    fc = cp
                else:
                    cn = val(cn)
                    fc, off = (cp + cn) / 2, off + (cp - cn) / 2
                out += [sp.sympify(ia[vstart[k]], strict=True), val(j.viscous), fc, off]
        return out
    return robot.memo.get(("identification", "standard_values", bool(numeric)), run)


def standard_parameters(robot, numeric=False):
    """``(names, values)``: see the module docstring and :func:`standard_values`."""
    return list(layout(robot).names), list(standard_values(robot, numeric))


def numeric_values(robot) -> np.ndarray:
    """The standard parameters as floats (every parameter the inertials use needs a value)."""
    vals = standard_values(robot, numeric=True)
    out = np.empty(len(vals))
    for k, v in enumerate(vals):
        if not v.is_number:
            names = ", ".join(sorted(map(str, v.free_symbols)))
            raise ValueError(f"standard parameter {layout(robot).names[k]} depends on {names}, which has no value")
        out[k] = float(v)
    return out


#: within a body: Ixx, Ixy, Ixz, Iyy, Iyz, Izz, then mx, my, mz, then m
_BODY_PRIORITY = (9, 6, 7, 8, 0, 1, 2, 3, 4, 5)


def priority(robot, column):
    """The order in which the base columns are chosen: body by body from the base; within a body its
    inertia, first moments, mass, then its drive (Khalil's order: the mass and first moments of
    link j are what link j-1 absorbs)."""
    lay = layout(robot)
    for i, cols in enumerate(lay.body):
        if column in cols:
            return (i, _BODY_PRIORITY[column - cols[0]])
        k = robot.coordinate_of[i]
        if robot.joints[i].mimic is None and lay.drive[k] and column in lay.drive[k]:
            return (i, 10 + column - lay.drive[k][0])
    raise IndexError(column)


def drive_columns(robot, friction=True, rotor=True) -> list:
    """The column indices kept when the drive columns ``Ia`` (``rotor``) or ``fv, fc, off``
    (``friction``) are left out."""
    lay = layout(robot)
    drop = set()
    for cols in lay.drive:
        if not cols:                       # a multi-DoF joint: no drive columns
            continue
        if not rotor:
            drop.add(cols[0])
        if not friction:
            drop.update(cols[1:])
    return [c for c in range(lay.size) if c not in drop]


# ----------------------------------------------------------------------------
# the parameters in the moving joint frames (where the base parameters are grouped)

#: Khalil & Dombre's names of the parameters of link j in its joint frame (``ZZ2``, ``MX3``, ``IA1``)
JOINT_BODY = ("M", "MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ")
JOINT_DRIVE = ("IA", "FV", "FC", "OFF")


def joint_frame_names(robot) -> list:
    """The names of the joint-frame parameters in column order (``M1, MX1, ..., ZZ1, IA1, FV1, FC1, OFF1, ...``)."""
    def run():
        out = []
        for nm in layout(robot).names:
            kind, j = nm.rsplit("_", 1)
            table = dict(zip(BODY + DRIVE, JOINT_BODY + JOINT_DRIVE))
            out.append(f"{table[kind]}{j}")
        return out
    return robot.memo.get(("identification", "joint_names"), run)


def link_to_joint(robot, numeric=False) -> sp.Matrix:
    """``T`` (``P x P``, SymPy, block diagonal) with ``pi_joint = T pi``: each body's ten parameters
    moved from its link frame to its moving joint frame (``T_joint_link = post``, identity for a URDF);
    the drive parameters unchanged."""
    def run():
        from ..dynamics.spatial import Inertia
        from ..engines import SYMPY
        lay = layout(robot)
        T = sp.eye(lay.size)
        phi = sp.symbols("phi0:10", real=True)
        for i, j in enumerate(robot.joints):
            post = j.post.subs(robot.parameter_values) if numeric else j.post
            if post == sp.eye(4):
                continue
            R, p = post[0:3, 0:3], post[0:3, 3:4]
            h = sp.Matrix(phi[1:4])
            Io = sp.Matrix(3, 3, lambda r, s: phi[4 + list(_TENSOR.values()).index(tuple(sorted((r, s))))])
            moved = Inertia(phi[0], h, Io).to_parent(SYMPY, R, p)
            out = [moved.m] + list(moved.h) + [moved.Io[r, s] for r, s in _TENSOR.values()]
            J = sp.Matrix(out).jacobian(sp.Matrix(phi)).applyfunc(sp.expand)
            c = lay.body[i]
            T[c[0]:c[-1] + 1, c[0]:c[-1] + 1] = J
        return T
    return robot.memo.get(("identification", "link_to_joint", bool(numeric)), run)
