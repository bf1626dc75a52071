"""The dynamic regressor ``Y(q, qd, qdd)`` with ``tau = Y pi`` (``pi`` the standard parameters of
:mod:`symkin.identification.parameters`), by the Newton-Euler recursion.

Written once against the engines (SymPy, CasADi SX, NumPy) over the bodies and parent array of
:mod:`symkin.dynamics.tree`, so chains and trees alike:

1. forward pass: each body's velocity ``v_i`` and acceleration ``a_i`` (gravity as the base's
   acceleration ``-g``) in its moving joint frame, as RNEA has them;
2. into the link frame (``post_i``, identity for a URDF): ``v, a`` and the axes ``S_j`` of body ``i``'s
   ancestors ``j`` (each carried down the tree once per body);
3. the Newton-Euler force ``I a + v x* I v`` is linear in the ten parameters of ``I``; its ten
   columns are the forces of the unit inertias (``m = 1``, ``h = e_k``, ``I = E_kl``), and the torque
   of joint ``j`` is ``S_j^T f`` for every body ``i`` at or below ``j``: ``Y[j, cols(i)] = S_j^T F_i``;
4. the drive columns ``qdd_k, qd_k, sign(qd_k), 1`` of ``Ia, fv, fc, off`` (a multi-DoF joint's four
   shared by its velocity coordinates ``k``, :mod:`symkin.identification.parameters`; the ``Ia`` column
   of a free-flyer or planar joint adds its velocity product, :func:`symkin.dynamics.friction.armature_coriolis`);
5. mimic bodies fold into their master coordinate as ``tau`` does (:meth:`Tree.project`).

No derivative of ``tau`` is taken.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from ..dynamics import friction as fr
from ..dynamics import recursive as rb
from ..dynamics.builders import tree_sx
from ..dynamics.spatial import (
    Inertia,
    add6,
    cross_motion,
    dot6,
    motion_to_child,
    scale6,
)
from .. import joints as J
from ..engines.casadi import bound_buffers
from ..kinematics.sx import make
from ..quantities import builder
from . import parameters as par


def _unit_inertias(E):
    """The ten inertias ``(m, h, Io)`` with one standard parameter 1 and the rest 0 (column order)."""
    z3, z33 = E.zeros(3, 1), E.zeros(3, 3)
    out = [Inertia(1, z3, z33)]
    for k in range(3):
        out.append(Inertia(0, E.matrix([[1 if r == k else 0] for r in range(3)]), z33))
    for r, s in par._TENSOR.values():
        out.append(Inertia(0, z3, E.matrix([[1 if {a, b} == {r, s} else 0 for b in range(3)] for a in range(3)])))
    return out


def _post(E, chain, i):
    """``(R, p)`` of ``T_joint_link = post_i``, or ``None`` for the identity."""
    P = E.clean(chain.post[i])
    vals = [E.value(P[r, c]) for r in range(3) for c in range(4)]
    ident = [1.0 if (r == c) else 0.0 for r in range(3) for c in range(4)]
    if vals == ident:
        return None
    return P[0:3, 0:3], P[0:3, 3:4]


def regressor_rows(tree, q, qd, qdd, kin=None, frame="link") -> list:
    """``Y`` as nested lists (``n`` rows, one column per standard parameter) in the tree's engine.

    ``frame="joint"``: the columns of the parameters in the moving joint frames instead of the link
    frames (the same for a URDF; what the base parameters are grouped in)."""
    E = tree.E
    chain = tree.chain
    kin = kin if kin is not None and kin.v is not None else rb.Kinematics(tree, q, qd)
    qddb = tree.body_rates(qdd)
    units = _unit_inertias(E)
    body_cols = _body_columns(chain)
    width = sum(len(c) for c in body_cols) + sum(len(c) for c in {c for c in _drive_columns(chain) if c is not None})
    rows = [[0] * width for _ in range(tree.nb)]
    zero = E.zeros(3, 1)
    a_base = (-tree.gravity, zero)
    acc, axes = [], []
    for i, b in enumerate(tree.bodies):
        R, p = kin.X[i]
        a = motion_to_child(E, R, p, a_base if b.parent < 0 else acc[b.parent])
        a = add6(add6(a, scale6(qddb[i], b.S)), cross_motion(E, kin.v[i], scale6(kin.qdb[i], b.S)))
        acc.append(a)
        up = [] if b.parent < 0 else [(j, motion_to_child(E, R, p, s)) for j, s in axes[b.parent]]
        axes.append(up + [(i, b.S)])
        v, ax = kin.v[i], axes[i]
        P = _post(E, chain, i) if frame == "link" else None
        if P is not None:                    # the link frame, where the parameters are given
            v, a = motion_to_child(E, *P, v), motion_to_child(E, *P, a)
            ax = [(j, motion_to_child(E, *P, s)) for j, s in ax]
        for c, unit in zip(body_cols[i], units):
            f = unit.body_force(E, a, v)
            for j, s in ax:
                rows[j][c] = dot6(E, s, f)
    out = [tree.project([rows[i][c] for i in range(tree.nb)]) for c in range(width)]
    Y = [[out[c][k] for c in range(width)] for k in range(tree.n)]
    product = fr.armature_bias(chain, qd, unit=True)   # the velocity product of a unit motor inertia
    for k, cols in enumerate(_drive_columns(chain)):
        if cols is None:                   # a velocity coordinate without a drive (a free-flyer's)
            continue
        Y[k][cols[0]] = fr.plus([qdd[k]], [product[k]])[0]
        Y[k][cols[1]] = qd[k]
        Y[k][cols[2]] = E.sign(qd[k])
        Y[k][cols[3]] = 1
    return Y


def _carries_link(chain, i) -> bool:
    """Body ``i`` holds a link's ten parameters: every body but the leading (massless) members of a
    multi-DoF joint, whose link is on its last member (:mod:`symkin.kinematics.chain`)."""
    m = chain.multi[i]
    return m is None or m[1] == J.dimensions(m[0])[1] - 1


def _has_drive(chain, i) -> bool:
    """Body ``i``'s joint has drive columns (:attr:`symkin.model.Joint.has_drive`): a 1-DoF coordinate, or
    a multi-DoF joint given a motor inertia or friction (its columns follow the link's, on its last member)."""
    return chain.plain(i) and chain.driven[i]


def _body_columns(chain):
    cols, at = [], 0
    for i in range(chain.nb):
        if not _carries_link(chain, i):
            cols.append(range(at, at))
            continue
        cols.append(range(at, at + len(par.BODY)))
        at += len(par.BODY) + (len(par.DRIVE) if _has_drive(chain, i) else 0)
    return cols


def _drive_columns(chain):
    """Per velocity coordinate, its four drive columns (``None`` without a drive: a free-flyer's); the
    velocity coordinates of a multi-DoF joint share their joint's four."""
    out, at = [None] * chain.n, 0
    for i in range(chain.nb):
        if not _carries_link(chain, i):
            continue
        at += len(par.BODY)
        if _has_drive(chain, i):
            m = chain.multi[i]
            members = range(m[1] + 1) if m is not None else [0]     # the last member: its joint's nv coordinates
            for k in members:
                out[chain.coord[i] - k] = range(at, at + len(par.DRIVE))
            at += len(par.DRIVE)
    return out


# ----------------------------------------------------------------------------
# SymPy and CasADi


def symbolic(robot, numeric=False, frame="link") -> sp.Matrix:
    """``Y(q, qd, qdd)`` in ``robot.q``, ``robot.qd``, ``robot.qdd`` (SymPy, n x columns)."""
    def run():
        tree = robot.memo.get(("identification", "tree_sympy", bool(numeric)),
                              lambda: rb.compile_tree(robot.chain(numeric)))
        return sp.Matrix(regressor_rows(tree, list(robot.q), list(robot.qd), list(robot.qdd), frame=frame))
    return robot.memo.get(("identification", "regressor_sympy", bool(numeric), frame), run)


def regressor_sx(robot, frame="link"):
    """``(Y, symbols)``: the regressor in CasADi SX over the robot's input symbols (cached)."""
    def run():
        tree, s = tree_sx(robot)
        n = robot.n
        Y = regressor_rows(tree, [s.q[k] for k in range(robot.nq)], [s.qd[k] for k in range(n)],
                           [s.qdd[k] for k in range(n)], frame=frame)
        return ca.vertcat(*[ca.horzcat(*[ca.SX(x) if not isinstance(x, ca.SX) else x for x in r]) for r in Y]), s
    return robot.memo.get(("identification", "regressor_sx", frame), run)


def joint_frame_function(robot) -> ca.Function:
    """The regressor of the joint-frame parameters as a CasADi Function (what the structure is found on)."""
    def run():
        Y, s = regressor_sx(robot, "joint")
        return make("regressor_joint", robot, s, ("q", "qd", "qdd"), ca.cse(Y), "Y")
    return robot.memo.get(("identification", "regressor_joint_fn"), run)


def smooth_coulomb_function(robot, widths) -> ca.Function:
    """:func:`joint_frame_function` with each Coulomb column ``sign(qd_k)`` replaced by the smooth
    ``tanh(qd_k / widths[k])`` (what ``excite`` optimises: the sign makes the criterion jump wherever
    a sample's speed crosses zero, which stalls a gradient-based optimiser); cached per ``widths``."""
    widths = tuple(float(w) for w in widths)

    def run():
        Y, s = regressor_sx(robot, "joint")
        Y = ca.SX(Y)
        tree, _ = tree_sx(robot)
        for k, cols in enumerate(_drive_columns(tree.chain)):
            if cols is not None:
                Y[k, cols[2]] = ca.tanh(s.qd[k] / widths[k])
        return make("regressor_joint_smooth", robot, s, ("q", "qd", "qdd"), ca.cse(Y), "Y")
    return robot.memo.get(("identification", "regressor_joint_smooth", widths), run)


@builder("regressor", inputs=("q", "qd", "qdd"), kind="matrix",
         summary="Y(q, qd, qdd) with tau = Y pi: pi the standard parameters (10 per body at the link frame, "
                 "then Ia, fv, fc, off per joint)")
def _build_regressor(robot, chain, s):
    Y, _ = regressor_sx(robot)
    return make("regressor", robot, s, ("q", "qd", "qdd"), ca.cse(Y), "Y")


# ----------------------------------------------------------------------------
# numeric, stacked over many states


def stacked(robot, Q, QD, QDD, quantity="regressor", params=None) -> np.ndarray:
    """``Y`` (or ``Y_b``, or any ``(q, qd, qdd)`` Function's matrix) of ``N`` states stacked:
    ``(N n) x columns``, state by state (rows ``k n ... k n + n - 1`` are state ``k``).
    ``Q, QD, QDD``: ``(N, n)`` arrays; ``quantity``: a name or a CasADi Function; ``params``: the
    free parameters' values when the robot has any."""
    Q, QD, QDD = (np.atleast_2d(np.asarray(x, float)) for x in (Q, QD, QDD))
    N, n = QD.shape                        # Q has nq columns, the rates nv = n (the rows of Y)
    f = robot.function(quantity) if isinstance(quantity, str) else quantity
    args = [Q.T, QD.T, QDD.T]
    if robot.free_parameters:
        pv = np.asarray(params, float).reshape(-1, 1)
        args.append(np.repeat(pv, N, axis=1))
    m = min(4096, N)                       # one mapped function per size: the last block is padded
    F = robot.memo.get(("identification", "map", f.name(), m), lambda: _Mapped(f, m))
    blocks = []
    for start in range(0, N, m):
        part = [a[:, start:start + m] for a in args]
        k = part[0].shape[1]
        if k < m:
            part = [np.hstack([x, np.repeat(x[:, -1:], m - k, axis=1)]) for x in part]
        out = F(*part)
        width = out.shape[1] // m
        blocks.append(out.reshape(n, m, width).transpose(1, 0, 2)[:k].reshape(k * n, width))
    return np.vstack(blocks)


class _Mapped:
    """``f`` (densified) mapped over ``m`` states and called through preallocated NumPy buffers
    (no DM conversion of the large output)."""

    def __init__(self, f, m):
        x = f.sx_in()
        dense = ca.Function(f.name() + "_dense", x, [ca.densify(f(*x))], f.name_in(), f.name_out())
        F = dense.map(m, "serial")
        (self._buf, self._run), self._ins, self._out = bound_buffers(F)
        self._shape = (F.size1_out(0), F.size2_out(0))

    def __call__(self, *args):
        for a, x in zip(self._ins, args):
            a[:] = np.asarray(x, float).reshape(-1, order="F")
        self._run()
        return self._out.reshape(self._shape, order="F").copy()


def nonzero_columns(Y) -> list:
    """Per row of the SX matrix ``Y``: the columns whose entry is not structurally zero."""
    return [[c for c in range(Y.size2()) if Y.has_nz(j, c) and not Y[j, c].is_zero()] for j in range(Y.size1())]


def rows_function(robot, B):
    """``(g, nz, keep)``: the CasADi function of ``q, qd, qdd`` whose output ``y<j+1>`` is row ``j`` of
    ``B``'s base regressor on its columns ``nz[j]`` that are not structurally zero, for the joints
    ``keep`` that have any (what :mod:`.kernel` compiles); cached on the robot."""
    def build():
        from .stream import regressor_function
        f, cols = regressor_function(robot, B)
        x = f.sx_in()
        Y = f(*x)
        if cols is not None:
            Y = Y[:, cols]
        nz = nonzero_columns(Y)
        keep = [j for j in range(robot.n) if nz[j]]
        outs = [ca.densify(Y[j, nz[j]].T) for j in keep]
        return ca.Function("rows", x, outs, ["q", "qd", "qdd"], [f"y{j + 1}" for j in keep]), nz, keep
    return robot.memo.get(("identification", "rows_function", tuple(B.names)), build)
