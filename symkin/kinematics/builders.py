"""The CasADi builders of the kinematic quantities (registered in :mod:`symkin.quantities`)."""
from __future__ import annotations

import casadi as ca

from .. import kinematics as kin
from ..quantities import builder, link_suffix
from .sx import make


@builder("fk", inputs=("q",), kind="matrix", options=("link",), kinematic=True, extras=("point",),
         summary="T_world_tool(q): the 4 x 4 pose of the tool frame (or of a named link) in the world frame")
def _fk(robot, chain, s, link=None):
    out_name = "T_world_tool" if link is None or robot.tips == [link] else "T_world_link"
    return make("fk" + link_suffix(robot, link), robot, s, ("q",), kin.forward_kinematics(chain, s.q, link), out_name)


@builder("frames", inputs=("q",), kind="matrix", kinematic=True, evaluable=False, exportable=False,
         summary="[T_world_1, ..., T_world_tool]: every moving link's pose, then the tool's, side by side")
def _frames(robot, chain, s):
    """Every moving link's frame, then the tool, stacked: a 4 x 4(n+1) matrix [T_world_1, ..., T_world_tool]."""
    _, lf, T = kin.frames(chain, s.q, robot.tips[0])
    return make("frames", robot, s, ("q",), ca.horzcat(*lf, T), "T_world_links")


@builder("jacobian", inputs=("q",), kind="matrix", options=("frame", "link"), kinematic=True,
         summary="J(q): the 6 x n Jacobian of the tool (or of a named link), rows [v; w], in the base, space or body frame")
def _jacobian(robot, chain, s, frame="base", link=None):
    frame = kin.Frame.parse(frame)
    return make(f"jacobian_{frame.value}" + link_suffix(robot, link), robot, s, ("q",),
                kin.jacobian(chain, s.q, frame, link), f"J_{frame.value}")


@builder("jacobian_dot", inputs=("q", "qd"), kind="matrix", options=("frame", "link"), kinematic=True,
         summary="J_dot(q, qd): its time derivative, so J_dot qd + J qdd is the acceleration")
def _jacobian_dot(robot, chain, s, frame="base", link=None):
    frame = kin.Frame.parse(frame)
    out = kin.jacobian_derivative(chain, s.q, s.qd, frame, link)
    return make(f"jacobian_dot_{frame.value}" + link_suffix(robot, link), robot, s, ("q", "qd"), out,
                f"Jdot_{frame.value}")


@builder("frame_bias", inputs=("q", "qd"), kind="vector", options=("frame", "link"), kinematic=True,
         summary="J_dot(q, qd) qd: the frame's acceleration at zero qdd (the bias of a contact constraint "
                 "J qdd + J_dot qd = 0; frame base: the classical acceleration of its origin)")
def _frame_bias(robot, chain, s, frame="base", link=None):
    frame = kin.Frame.parse(frame)
    out = kin.jacobian_derivative(chain, s.q, s.qd, frame, link) @ s.qd
    return make(f"frame_bias_{frame.value}" + link_suffix(robot, link), robot, s, ("q", "qd"), out,
                f"Jdot_qd_{frame.value}")


@builder("analytic_jacobian", inputs=("q",), kind="matrix", options=("convention", "link"), kinematic=True,
         evaluable=False, exportable=False, summary="J_a(q): the Jacobian of [p; Euler angles] (rpy or zyz rates)")
def _analytic(robot, chain, s, convention="rpy", link=None):
    out = kin.analytic_jacobian(chain, s.q, convention, link)
    return make(f"analytic_jacobian_{convention}" + link_suffix(robot, link), robot, s, ("q",), out, "J_a")


@builder("manipulability", inputs=("q",), kind="scalar", kinematic=True, exportable=False,
         summary="w(q) = sqrt(det(J J^T)) of the task rows (Yoshikawa)")
def _manip(robot, chain, s):
    J = kin.jacobian(chain, s.q, kin.Frame.BASE)
    return make("manipulability", robot, s, ("q",), kin.manipulability(chain.E, J[robot.task_rows(), :]), "w")


@builder("jacobian_determinant", inputs=("q",), kind="scalar", kinematic=True, exportable=False,
         summary="det J(q) of the square task Jacobian")
def _det(robot, chain, s):
    """``det`` of the square task part of the base Jacobian (rows ``robot.task_rows()``)."""
    J = kin.jacobian(chain, s.q, kin.Frame.BASE)
    rows = robot.task_rows()
    if len(rows) != robot.n:
        raise ValueError(f"the task Jacobian of {robot.name} is {len(rows)}x{robot.n}, not square; "
                         f"use manipulability")
    return make("jacobian_determinant", robot, s, ("q",), ca.det(J[rows, :]), "det_J")


@builder("statics", inputs=("q", "wrench"), kind="vector", options=("frame", "link"), kinematic=True,
         exportable=False,
         summary="tau = J^T F: the joint torques that balance a wrench F = [f; m] on the tool, given in the Jacobian's frame")
def _statics(robot, chain, s, frame="base", link=None):
    """``tau = J^T F``: joint torques balancing a wrench ``F = [f; m]`` on the tool (or ``link``) in ``frame``."""
    frame = kin.Frame.parse(frame)
    F = ca.SX.sym("F", 6)
    J = kin.jacobian(chain, s.q, frame, link)
    names, args = s.inputs("q")
    names.insert(1, "F")
    args.insert(1, F)
    return ca.Function(f"{robot.name}_statics_{frame.value}" + link_suffix(robot, link), args, [J.T @ F],
                       names, ["tau"])
