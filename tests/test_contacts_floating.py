"""A quadruped standing on four point contacts: example-robot-data's solo12 on a free-flyer base
(``floating_base=True``) with its four feet held on the ground (``contacts={foot: point}``), against
Pinocchio's ``constraintDynamics`` (``JointModelFreeFlyer`` model parsed from the same URDF, four
CONTACT_3D rigid constraint models, LOCAL_WORLD_ALIGNED, mu = 0) -- the Pinocchio side is built from
the file by Pinocchio alone, symkin only chooses the stance.

* ``qdd`` and ``lambda`` at seeded random states (random base pose and joints, so the feet are away
  from their points too: the accelerations do not depend on phi without Baumgarte): 1e-9 relative;
* ``Phi_q`` equals the feet's LOCAL_WORLD_ALIGNED linear Jacobians and ``Phi_q qdd = gamma`` (the
  accelerations are contact-consistent) to 1e-10;
* statics: at the stance, at rest, the joint torques ``tau = g - Phi_q^T lambda*`` of the smallest
  contact forces ``lambda*`` that carry the base (``Phi_b^T lambda* = g_b``, ``g`` from Pinocchio) hold
  the robot still: the constrained ``qdd`` is 0, ``lambda`` is ``lambda*``, its vertical components
  sum to the robot's weight (the URDF's masses times g) and its horizontal ones to 0.
* the same through the CLI (``--floating-base --contact FOOT``) equals the Python function.
"""
from __future__ import annotations

import numpy as np
import pytest

import symkin
from helpers import run
from robot_data import urdf

pin = pytest.importorskip("pinocchio")

FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
REL = "solo_description/robots/solo12.urdf"
#: the stance: base 0.25 m up, every leg bent (HAA 0, HFE +-0.8, KFE -+1.6, Pinocchio's joint order)
STANCE_JOINTS = [0.0, 0.8, -1.6, 0.0, 0.8, -1.6, 0.0, -0.8, 1.6, 0.0, -0.8, 1.6]
TOL = 1e-9


def _close(a, b, rel=TOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    err = float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))
    assert err <= rel, err


@pytest.fixture(scope="module")
def solo():
    path = str(urdf(REL))
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    data = model.createData()
    q_stand = np.concatenate([[0, 0, 0.25, 0, 0, 0, 1], STANCE_JOINTS])
    pin.framesForwardKinematics(model, data, q_stand)
    points = {f: data.oMf[model.getFrameId(f)].translation.copy() for f in FEET}
    robot = symkin.load(path, floating_base=True, contacts={f: points[f].tolist() for f in FEET})
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    # symkin's coordinates are Pinocchio's (same URDF order): checked, so q and v pass unchanged
    assert (robot.nq, robot.nv) == (model.nq, model.nv) == (19, 18)
    assert [j.name for j in robot.coordinates][1:] == list(model.names)[2:]
    cms = pin.StdVec_RigidConstraintModel()
    for f in FEET:
        fr = model.frames[model.getFrameId(f)]
        cms.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, fr.parentJoint, fr.placement, 0,
                                            pin.SE3(np.eye(3), points[f]), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
    fns = {k: robot.numeric(k, friction=False) for k in ("qdd", "constraint_forces")}
    fns.update({k: robot.numeric(k) for k in ("constraint_jacobian", "constraint_bias", "constraint")})
    return robot, model, cms, q_stand, fns


def _pin_dynamics(model, cms, q, v, tau):
    data = model.createData()
    datas = pin.StdVec_RigidConstraintData()
    for cm in cms:
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, cms, datas)
    ddq = pin.constraintDynamics(model, data, q, v, tau, cms, datas, pin.ProximalSettings(1e-14, 0.0, 1))
    return np.array(ddq), np.array(data.lambda_c)


def test_contact_rows_and_the_stance(solo):
    robot, model, cms, q_stand, f = solo
    assert robot.constraint_rows[:3] == ["contact_FL_FOOT.x", "contact_FL_FOOT.y", "contact_FL_FOOT.z"]
    assert len(robot.constraint_rows) == 12
    assert np.max(np.abs(f["constraint"](q_stand))) < 1e-12          # the feet are on their points


def test_qdd_and_lambda_equal_pinocchio_at_random_states(solo):
    robot, model, cms, _, f = solo
    data = model.createData()
    rng = np.random.default_rng(2612)
    for _ in range(4):
        q = robot.random_configuration(rng)
        v, tau = rng.uniform(-2, 2, (2, robot.nv))
        tau[:6] = 0                                                # the base is not actuated
        qdd, lam = f["qdd"](q, v, tau), f["constraint_forces"](q, v, tau)
        ddq_p, lam_p = _pin_dynamics(model, cms, q, v, tau)
        _close(qdd, ddq_p)
        _close(lam, lam_p)
        # Phi_q is the feet's linear Jacobian (world axes), and the accelerations are contact-consistent
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = np.vstack([pin.getFrameJacobian(model, data, model.getFrameId(ft), pin.LOCAL_WORLD_ALIGNED)[:3]
                       for ft in FEET])
        Phi = f["constraint_jacobian"](q)
        _close(Phi, J, 1e-12)
        _close(Phi @ qdd, f["constraint_bias"](q, v), 1e-10)


def test_standing_statics_carry_the_weight(solo):
    robot, model, cms, q, f = solo
    data = model.createData()
    g = pin.computeGeneralizedGravity(model, data, q)
    Phi = f["constraint_jacobian"](q)
    lam = np.linalg.lstsq(Phi[:, :6].T, g[:6], rcond=None)[0]      # the smallest forces that carry the base
    tau = g - Phi.T @ lam
    assert np.max(np.abs(tau[:6])) < 1e-10                          # nothing on the base
    zero = np.zeros(robot.nv)
    _close(f["qdd"](q, zero, tau), zero, 1e-10)
    _close(f["constraint_forces"](q, zero, tau), lam)
    _close(_pin_dynamics(model, cms, q, zero, tau)[1], lam)
    weight = sum(Y.mass for Y in model.inertias) * -model.gravity.linear[2]
    F = lam.reshape(4, 3)
    assert abs(F[:, 2].sum() - weight) < 1e-9 * weight and np.max(np.abs(F[:, :2].sum(axis=0))) < 1e-9 * weight
    assert np.all(F[:, 2] > 0)                                     # every foot pushes on the ground


def test_the_command_line_gives_the_same(solo, capsys):
    robot, model, cms, _, f = solo
    contacts = [x for ft in FEET for x in ("--contact", ft)]
    rng = np.random.default_rng(5)
    q = robot.random_configuration(rng)
    v, tau = rng.uniform(-1, 1, (2, robot.nv))
    fmt = lambda x: ",".join(repr(float(a)) for a in x)      # noqa: E731
    rc, out, err = run(capsys, "eval", str(urdf(REL)), "constraint_forces", "--floating-base", *contacts,
                       "--q", fmt(q), "--qd", fmt(v), "--tau", fmt(tau), "--json")
    assert rc == 0, err
    import json
    got = np.array(json.loads(out)["value"], dtype=float).ravel()
    # the CLI's contacts are at the neutral configuration's feet: lambda does not depend on where the
    # points are (no Baumgarte term), so it equals the stance robot's (the URDF has no friction)
    _close(got, f["constraint_forces"](q, v, tau))


def test_no_coordinate_reduction_on_a_floating_base(solo):
    """The independent-coordinate reduction is for 1-DoF mechanisms: one clear error on a floating base."""
    from symkin.errors import InputError
    robot = solo[0]
    for call in (robot.independent_coordinates, lambda: robot.function("null_space"),
                 lambda: symkin.assemble(robot, [0.0] * 6)):
        with pytest.raises(InputError, match="multi-DoF joints .a floating base.*KKT form"):
            call()
