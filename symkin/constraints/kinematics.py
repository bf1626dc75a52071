"""The constraint residual ``phi(q)``, its Jacobian ``Phi_q`` and the acceleration bias ``gamma``
(``Phi_q qdd = gamma``), written once against the engines (CasADi SX for the functions, SymPy for the
printed equations).

``Phi_q`` is the Jacobian of the constraint *velocity* ``Phi_q qd``: ``d phi / dq`` for the point and
joint rows; for the rotation rows of a pose the relative angular velocity ``J_w,a - J_w,b`` (world
axes), which equals ``d phi / dq`` wherever the constraint holds. ``gamma = -d(Phi_q qd)/dq qd``.
With multi-DoF joints (a floating base) ``qd`` is the velocity ``v`` (nv entries) and the derivatives
are taken in the tangent space: ``Phi_q = d phi / dq T(q)`` (``T``: :func:`symkin.joints.tangent_map`,
``dq/dt = T(q) v``), ``gamma = -d(Phi_q v)/dt`` as ``q`` moves with ``v`` (Pinocchio's convention).
"""
from __future__ import annotations

from .. import kinematics as kin


def _joint_index(robot, name):
    for i, j in enumerate(robot.joints):
        if j.name == name:
            return i
    raise ValueError(f"no joint {name!r}")


def prepare(robot, E, symbols=None, numeric=False, constraints=None):
    """The constraints' constants in engine ``E``: ``[(constraint, a_offset, b_offset, coefficients)]``
    (parameter values substituted as :func:`symkin.kinematics.compile_chain` does)."""
    import sympy as sp
    subs = robot.parameter_values if (numeric or not E.keeps_parameters) else {}

    def conv(x):
        x = sp.sympify(x) if not isinstance(x, sp.MatrixBase) else x
        return E.const(x.subs(subs) if subs else x, symbols)
    cs = robot.constraints if constraints is None else constraints
    return [(c, conv(c.a_offset), conv(c.b_offset), [conv(k) for k in c.polynomial]) for c in cs]


def residual_rows(robot, chain, q, prepared, link_frames=None):
    """``(phi rows, angular rows or None)`` of one constraint: a list of scalars, and for a pose the 3 x n
    relative angular-velocity Jacobian of its rotation rows (world axes). ``link_frames``: the bodies'
    poses (:func:`symkin.kinematics.body_poses`) when the caller has them (computed once for all rows)."""
    E = chain.E
    c, a_off, b_off, coefs = prepared
    if c.type == "joint":
        qb = chain.body_values(q)
        qa = qb[_joint_index(robot, c.a)]
        x = qb[_joint_index(robot, c.b)] if c.b else 0
        f = 0
        for k, coef in enumerate(coefs):
            f = f + coef * (x ** k if k else 1)
        return [qa - f], None
    if link_frames is None:
        link_frames = kin.body_poses(chain, q)[1]
    Ta = kin.frame_pose(chain, link_frames, c.a) @ a_off
    Tb = b_off if c.b is None else kin.frame_pose(chain, link_frames, c.b) @ b_off
    rows = [Ta[i, 3] - Tb[i, 3] for i in range(3)]
    W = None
    if c.type == "pose":
        Ra, Rb = Ta[0:3, 0:3], Tb[0:3, 0:3]
        Rrel = Rb.T @ Ra
        v = [(Rrel[2, 1] - Rrel[1, 2]) / 2, (Rrel[0, 2] - Rrel[2, 0]) / 2, (Rrel[1, 0] - Rrel[0, 1]) / 2]
        w = Rb @ E.column(v)
        rows += [w[i, 0] for i in range(3)]
        Ja = kin.jacobian(chain, q, kin.Frame.BASE, c.a)[3:6, :]
        W = Ja if c.b is None else Ja - kin.jacobian(chain, q, kin.Frame.BASE, c.b)[3:6, :]
    return rows, W


def _point_jacobian(chain, poses, twists, frame, offset):
    """The 3 x n world-axes Jacobian of the point ``frame * offset`` from the bodies' spatial twists
    (``v - p x w`` of each column: the geometric form, no differentiation)."""
    from ..kinematics.jacobians import change_point, space_jacobian_of
    b, _ = chain.frame(frame)
    p = (kin.frame_pose(chain, poses, frame) @ offset)[0:3, 3]
    return change_point(chain.E, space_jacobian_of(chain, twists, b), p)[0:3, :]


def constraint_terms(robot, chain, q, qd, prepared, with_bias=True, geometric=False):
    """``(phi, Phi_q, gamma)`` as engine matrices (m x 1, m x n, m x 1) of the prepared constraints
    (:func:`prepare`; ``gamma`` is None unless ``with_bias``). ``geometric``: the position rows' Jacobian
    from the joints' world twists (equal to ``d phi / dq``, fewer operations than differentiating the
    poses; single-DoF joints only), as the generated functions use it; else by differentiation (the
    printed equations)."""
    E = chain.E
    n = robot.n
    qcol = E.as_column(q)
    T = tangent(chain, q, n) if chain.multi_dof else None
    qdcol = E.as_column(qd) if with_bias else None
    qdot = None if qdcol is None else (chain.q_rate(qcol, qdcol) if chain.multi_dof else qdcol)
    phi, jac, vel = [], [], []
    poses = kin.body_poses(chain, q) if any(item[0].type != "joint" for item in prepared) else (None, None)
    link_frames = poses[1]
    geometric = geometric and not chain.multi_dof and link_frames is not None
    twists = kin.space_twists(chain, poses[0]) if geometric else None
    for item in prepared:
        c = item[0]
        rows, W = residual_rows(robot, chain, q, item, link_frames)
        col = E.column(rows)
        if geometric and c.type != "joint":
            J = _point_jacobian(chain, link_frames, twists, c.a, item[1])
            if c.b is not None:
                J = J - _point_jacobian(chain, link_frames, twists, c.b, item[2])
        else:
            J = E.jacobian(col, qcol)
        if T is not None:
            J = J @ T
        dv = None if qdot is None else E.jvp(col, qcol, qdot)        # the rows' rates, Phi_q qd
        for k in c.axes:
            phi.append(rows[k])
            rot = W is not None and k >= 3
            jac.append([W[k - 3, j] for j in range(n)] if rot else [J[k, j] for j in range(n)])
            if dv is not None:
                vel.append((W[k - 3:k - 2, :] @ qdcol)[0, 0] if rot else dv[k, 0])
    if not phi:
        raise ValueError(f"{robot.name} has no constraints")
    Phi = E.matrix(jac)
    # gamma = -d(Phi_q qd)/dt at qdd = 0: one more directional derivative of the rates (forward mode)
    gamma = None if qdot is None else -E.jvp(E.column(vel), qcol, qdot)
    return E.column(phi), Phi, gamma

def tangent(chain, q, nv):
    """The ``nq x nv`` map ``T(q)`` with ``dq/dt = T(q) v``, column by column from :meth:`Chain.q_rate`."""
    E = chain.E
    cols = [chain.q_rate(q, [1 if r == c else 0 for r in range(nv)]) for c in range(nv)]
    return E.matrix([[cols[c][r, 0] for c in range(nv)] for r in range(chain.nq)])
