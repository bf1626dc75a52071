"""A Pinocchio model of any (numeric, fixed-base) symkin robot, built joint by joint through Pinocchio's
API from the model's data (``pre``, twist, ``post``, inertials, motor inertia), and Pinocchio's rigid
constraint models of the robot's constraints -- written for the tests, independently of symkin's
algorithms (only the model's constants are shared).

symkin: ``T_world_i = T_world_parent * pre_i * exp([xi_i] q_i) * post_i``. A revolute twist
``[v; w]`` is a rotation about ``w`` through ``p = w x v``, so Pinocchio's joint frame is
``post_parent * pre_i * T(p)`` (a ``RevoluteUnaligned(w)``) and the link frame is ``T(-p) * post_i`` in it.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

pin = __import__("pytest").importorskip("pinocchio")


def _num(m, values):
    return np.array(sp.Matrix(m).subs(values).evalf(), dtype=float)


def _se3(T):
    return pin.SE3(np.array(T[:3, :3], dtype=float), np.array(T[:3, 3], dtype=float))


def pinocchio_model(robot):
    """``(model, link_frames)``: Pinocchio's model and, per symkin frame name, ``(joint id, placement)``."""
    values = robot.parameter_values
    model = pin.Model()
    model.gravity.linear = _num(robot.gravity, values).reshape(-1)
    post = {-1: _num(robot.base, values)}
    ids = {-1: 0}
    armature = []
    for i, j in enumerate(robot.joints):
        assert j.mimic is None
        tw = _num(j.twist, values).reshape(-1)
        v, w = tw[:3], tw[3:]
        T = np.eye(4)
        if np.linalg.norm(w) > 0:
            T[:3, 3] = np.cross(w, v)
            jm = pin.JointModelRevoluteUnaligned(w)
        else:
            jm = pin.JointModelPrismaticUnaligned(v)
        placement = post[j.parent] @ _num(j.pre, values) @ T
        jid = model.addJoint(ids[j.parent], jm, _se3(placement), j.name)
        ids[i] = jid
        back = np.eye(4)
        back[:3, 3] = -T[:3, 3]
        post[i] = back @ _num(j.post, values)
        link = j.link
        Y = pin.Inertia(float(_num(sp.Matrix([link.mass]), values)[0, 0]), _num(link.com, values).reshape(-1),
                        _num(link.inertia, values))
        model.appendBodyToJoint(jid, Y, _se3(post[i]))
        armature.append(float(_num(sp.Matrix([j.gear_ratio ** 2 * j.motor_inertia]), values)[0, 0]))
    model.armature = np.array(armature)
    frames = {lk.name: (ids[lk.joint], post[lk.joint] @ _num(lk.offset, values)) for lk in robot.links}
    return model, frames


def constraint_models(robot, model, frames):
    """Pinocchio's ``RigidConstraintModel`` of each symkin constraint (point -> CONTACT_3D, pose ->
    CONTACT_6D), expressed LOCAL_WORLD_ALIGNED (world axes at the contact point, as symkin's rows)."""
    values = robot.parameter_values
    out = []
    for c in robot.constraints:
        assert c.type in ("point", "pose")
        ja, Pa = frames[c.a]
        Pa = Pa @ _num(c.a_offset, values)
        if c.b is None:
            jb, Pb = 0, _num(c.b_offset, values)
        else:
            jb, Pb = frames[c.b]
            Pb = Pb @ _num(c.b_offset, values)
        kind = pin.ContactType.CONTACT_3D if c.type == "point" else pin.ContactType.CONTACT_6D
        out.append(pin.RigidConstraintModel(kind, model, ja, _se3(Pa), jb, _se3(Pb),
                                            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
    return out


def constraint_setup(model, cms):
    """``(data, models, datas)`` ready for ``pin.constraintDynamics``: the constraint models ``cms`` in
    Pinocchio's vectors with their data, ``initConstraintDynamics`` done."""
    data = model.createData()
    models = pin.StdVec_RigidConstraintModel()
    datas = pin.StdVec_RigidConstraintData()
    for cm in cms:
        models.append(cm)
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    return data, models, datas


def constrained_dynamics(model, cms, q, v, tau, mu=0.0):
    """``(ddq, lambda)`` of ``pin.constraintDynamics`` (mu > 0: the proximal iterations for redundant rows)."""
    data, models, datas = constraint_setup(model, cms)
    settings = pin.ProximalSettings(1e-14, mu, 200)
    ddq = pin.constraintDynamics(model, data, q, v, tau, models, datas, settings)
    return np.array(ddq), np.array(data.lambda_c)
