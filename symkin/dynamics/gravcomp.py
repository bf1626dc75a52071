"""Gravity compensation of bodies (MuJoCo's ``gravcomp``): a force ``-c m g`` at a body's centre of mass,
``c`` the body's ``gravcomp`` (1: the body floats), so that it feels ``(1 - c)`` of its weight.

MuJoCo applies it as the passive force ``qfrc_gravcomp = sum_b J_b^T (-c_b m_b g)`` (``J_b``: the
Jacobian of body b's centre of mass). symkin puts it into ``g(q)``, where the equations of motion have
gravity, from the potential ``P_c(q) = sum_b c_b m_b g^T p_b(q)``: ``g(q) = d(P + P_c)/dq`` with
``P = -sum_i m_i g^T p_ci``, and ``P + P_c`` is the potential energy (``potential_energy``).
``robot.gravity_compensation`` lists ``(frame, point in that frame, c m)``.
"""
from __future__ import annotations

import sympy as sp

from .. import kinematics as kin


def potential(robot, chain, q):
    """``P_c(q)`` in the chain's engine, or ``None`` when no body is compensated."""
    items = getattr(robot, "gravity_compensation", None) or []
    if not items:
        return None
    E = chain.E
    subs = robot.parameter_values if not E.keeps_parameters else {}
    P = 0
    for frame, point, weight in items:
        T = kin.forward_kinematics(chain, q, frame)
        ph = sp.Matrix(list(point) + [1])
        p = T @ E.const(ph.subs(subs) if subs else ph)
        P = P + E.const(sp.sympify(weight)) * (chain.gravity.T @ p[0:3, 0])[0, 0]
    return P


def torque(robot, chain, q):
    """``dP_c/dq`` (n x 1, the chain's engine), or ``None``."""
    P = potential(robot, chain, q)
    if P is None:
        return None
    E = chain.E
    dq = E.jacobian(E.column([P]) if not hasattr(P, "shape") else P, E.as_column(q)).T
    if getattr(robot, "nq", robot.n) == getattr(robot, "nv", robot.n):
        return dq
    from ..floating import tangent_map          # a multi-DoF joint: the derivative in the tangent space
    return tangent_map(robot, q, E).T @ dq
