"""Free and ball joints of an MJCF model against MuJoCo itself (mj_fullM, mj_rne, mj_kinematics, mj_jac).

The conventions differ and are converted here, explicitly:

* quaternions: MuJoCo ``qpos`` stores ``[w, x, y, z]``, symkin (Pinocchio) ``[x, y, z, w]``;
* the free joint's velocity: MuJoCo's ``qvel`` is ``[v_world; w_body]`` (the linear velocity of the
  body origin in world axes, the angular velocity in body axes), symkin's ``v`` is ``[v_body; w_body]``:
  ``qvel = P v`` with ``P = diag(R, I, I...)`` (``R`` the body's rotation), so ``M = P^T M_mj P``,
  ``tau = P^T tau_mj`` and MuJoCo's ``qacc`` of a symkin acceleration ``a`` is ``P a + [R (w x v_body); 0]``;
* the ball joint's ``qvel`` is the angular velocity in the child frame, as symkin's.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import symkin

mujoco = pytest.importorskip("mujoco")

MODEL = Path(__file__).parent / "data" / "mjcf" / "floating_ball.xml"
TOL = 1e-10


@pytest.fixture(scope="module")
def models():
    robot = symkin.load(str(MODEL))
    m = mujoco.MjModel.from_xml_path(str(MODEL))
    return robot, m, mujoco.MjData(m)


def to_mujoco(robot, m, q):
    """MuJoCo's qpos of symkin's q (joint by joint, quaternions reordered)."""
    qpos = np.zeros(m.nq)
    k = 0
    for j in robot.coordinates:
        adr = m.jnt_qposadr[m.joint(j.name if j.name != "torso_free" else 0).id]
        block = np.asarray(q[k:k + j.nq])
        if j.type.value == "free":
            qpos[adr:adr + 7] = np.r_[block[:3], block[6], block[3:6]]
        elif j.type.value == "spherical":
            qpos[adr:adr + 4] = np.r_[block[3], block[:3]]
        else:
            qpos[adr] = block[0]
        k += j.nq
    return qpos


def velocity_map(q, nv):
    """``P`` with ``qvel = P v`` (the free joint comes first)."""
    from symkin.joints import quaternion_matrix
    from symkin.engines import NUMPY
    P = np.eye(nv)
    P[0:3, 0:3] = np.asarray(quaternion_matrix(NUMPY, *q[3:7]), dtype=float)
    return P


def states(robot, count=4):
    rng = np.random.default_rng(11)
    for _ in range(count):
        yield robot.random_configuration(rng), *rng.uniform(-1.5, 1.5, (2, robot.nv))


def test_model(models):
    robot, m, _ = models
    assert (robot.nq, robot.nv) == (m.nq, m.nv) == (13, 11)
    assert robot.joint_names == ["torso_free", "shoulder", "elbow", "hip"]
    assert [j.type.value for j in robot.joints] == ["free", "spherical", "revolute", "revolute"]


def test_mass_matrix_and_rne(models):
    robot, m, d = models
    M, tau = robot.numeric("M"), robot.numeric("tau", friction=False)
    for q, v, a in states(robot):
        d.qpos[:] = to_mujoco(robot, m, q)
        P = velocity_map(q, robot.nv)
        d.qvel[:] = P @ v
        mujoco.mj_forward(m, d)
        Mmj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, Mmj)
        assert np.abs(M(q) - P.T @ Mmj @ P).max() < TOL
        # mj_rne with the acceleration MuJoCo sees: d/dt (P v) = P a + [R (w x v_body); 0]
        qacc = P @ a
        qacc[0:3] += P[0:3, 0:3] @ np.cross(v[3:6], v[0:3])
        d.qacc[:] = qacc
        out = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 1, out)
        assert np.abs(tau(q, v, a) - P.T @ out).max() < TOL * max(1.0, np.abs(out).max())


def test_kinematics_and_jacobians(models):
    robot, m, d = models
    for q, v, _ in states(robot, 3):
        d.qpos[:] = to_mujoco(robot, m, q)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        P = velocity_map(q, robot.nv)
        for body in ("torso", "upper_arm", "forearm", "thigh"):
            b = m.body(body).id
            T = robot.numeric("fk", link=body)(q)
            assert np.abs(T[:3, 3] - d.xpos[b]).max() < TOL
            assert np.abs(T[:3, :3] - d.xmat[b].reshape(3, 3)).max() < TOL
            jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jac(m, d, jacp, jacr, d.xpos[b], b)
            J = robot.numeric("jacobian", frame="base", link=body)(q)
            assert np.abs(J - np.vstack([jacp, jacr]) @ P).max() < TOL
        s = m.site("hand").id
        assert np.abs(robot.numeric("fk", link="hand")(q)[:3, 3] - d.site_xpos[s]).max() < TOL


def test_integrate_matches_mujoco(models):
    """mj_integratePos moves qpos by qvel dt with MuJoCo's conventions: symkin's integrate of the
    converted velocity reaches the same configuration."""
    robot, m, d = models
    for q, v, _ in states(robot, 3):
        qpos = to_mujoco(robot, m, q)
        P = velocity_map(q, robot.nv)
        # MuJoCo's free joint moves the position by v_world dt (not the SE(3) exponential): compare the
        # rotations (the quaternion parts) and the 1-DoF joints, whose updates agree
        mujoco.mj_integratePos(m, qpos, P @ v, 1.0)
        mine = to_mujoco(robot, m, robot.integrate(q, v))
        for lo, hi in ((3, 7), (7, 11)):          # free-joint quaternion, ball quaternion (same sign here)
            a, b = mine[lo:hi], qpos[lo:hi]
            assert min(np.abs(a - b).max(), np.abs(a + b).max()) < 1e-12
        assert np.abs(mine[11:] - qpos[11:]).max() < 1e-12
