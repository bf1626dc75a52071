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
    """MuJoCo's qpos of symkin's q (the joints in the same order, quaternions reordered)."""
    assert robot.n == m.nv and len(robot.coordinates) == m.njnt
    qpos = np.zeros(m.nq)
    k = 0
    for jid, j in enumerate(robot.coordinates):
        adr = m.jnt_qposadr[jid]
        block = np.asarray(q[k:k + j.nq])
        if j.type.value == "free":
            qpos[adr:adr + 7] = np.r_[block[:3], block[6], block[3:6]]
        elif j.type.value == "spherical":
            qpos[adr:adr + 4] = np.r_[block[3], block[:3]]
        else:
            qpos[adr] = block[0]
        k += j.nq
    return qpos


def velocity_map(robot, q):
    """``P`` with ``qvel = P v``: each free joint's linear velocity rotated into world axes."""
    from symkin.joints import quaternion_matrix
    from symkin.engines import NUMPY
    P = np.eye(robot.nv)
    iq = iv = 0
    for j in robot.coordinates:
        if j.type.value == "free":
            P[iv:iv + 3, iv:iv + 3] = np.asarray(quaternion_matrix(NUMPY, *q[iq + 3:iq + 7]), dtype=float)
        iq, iv = iq + j.nq, iv + j.nv
    return P


def free_bias(robot, q, v):
    """``dP/dt v``: each free joint's ``R (w x v_body)``."""
    P = velocity_map(robot, q)
    out = np.zeros(robot.nv)
    iq = iv = 0
    for j in robot.coordinates:
        if j.type.value == "free":
            out[iv:iv + 3] = P[iv:iv + 3, iv:iv + 3] @ np.cross(v[iv + 3:iv + 6], v[iv:iv + 3])
        iq, iv = iq + j.nq, iv + j.nv
    return out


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
        P = velocity_map(robot, q)
        d.qvel[:] = P @ v
        mujoco.mj_forward(m, d)
        Mmj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, Mmj)
        assert np.abs(M(q) - P.T @ Mmj @ P).max() < TOL
        # mj_rne with the acceleration MuJoCo sees: d/dt (P v) = P a + [R (w x v_body); 0]
        qacc = P @ a + free_bias(robot, q, v)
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
        P = velocity_map(robot, q)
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
        P = velocity_map(robot, q)
        # MuJoCo's free joint moves the position by v_world dt (not the SE(3) exponential): compare the
        # rotations (the quaternion parts) and the 1-DoF joints, whose updates agree
        mujoco.mj_integratePos(m, qpos, P @ v, 1.0)
        mine = to_mujoco(robot, m, robot.integrate(q, v))
        for lo, hi in ((3, 7), (7, 11)):          # free-joint quaternion, ball quaternion (same sign here)
            a, b = mine[lo:hi], qpos[lo:hi]
            assert min(np.abs(a - b).max(), np.abs(a + b).max()) < 1e-12
        assert np.abs(mine[11:] - qpos[11:]).max() < 1e-12


def test_mujoco_testdata_model(capsys):
    """MuJoCo's own test model (five free bodies, a ball joint, hinges, a slide): nq, nv and M, tau."""
    path = Path(mujoco.__file__).parent / "testdata" / "model.xml"
    if not path.is_file():
        pytest.skip("mujoco's testdata/model.xml is not there")
    with pytest.warns(Warning, match="stiffness"):
        robot = symkin.load(str(path))
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert (robot.nq, robot.nv) == (m.nq, m.nv)
    assert sum(j.type.value == "free" for j in robot.joints) == 5
    assert "head_free" in robot.joint_names                 # the unnamed free joint of body 'head'
    M, tau = robot.numeric("M"), robot.numeric("tau", friction=False)
    for q, v, a in states(robot, 2):
        d.qpos[:] = to_mujoco(robot, m, q)
        P = velocity_map(robot, q)
        d.qvel[:] = P @ v
        mujoco.mj_forward(m, d)
        Mmj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, Mmj)
        Mmj -= np.diag(m.dof_armature)
        assert np.abs(M(q) - np.diag(_armature(robot)) - P.T @ Mmj @ P).max() < 1e-9 * max(1, np.abs(Mmj).max())
        d.qacc[:] = P @ a + free_bias(robot, q, v)
        out = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 1, out)
        out -= d.qfrc_gravcomp          # the head's gravcomp="0.5": symkin's g holds it, MuJoCo's passive forces
        mine = tau(q, v, a) - _armature(robot) * a
        assert np.abs(mine - P.T @ out).max() < 1e-9 * max(1.0, np.abs(out).max())


def _armature(robot):
    return np.array([float(j.motor_inertia) if j.nv == 1 else 0.0 for j in robot.coordinates for _ in range(j.nv)])


def test_what_free_and_ball_joints_carry_is_not_dropped_silently(tmp_path):
    """MuJoCo gives a free or ball joint armature, damping and frictionloss on its dofs and a ball joint a
    range (a limit on its rotation angle; MuJoCo's testdata model.xml: wheel_0's armature and damping);
    symkin models none of them on a multi-DoF joint: a warning and a note each, naming the joint and the values."""
    path = tmp_path / "held.xml"
    path.write_text('<mujoco><compiler angle="radian"/><worldbody><body name="torso" pos="0 0 1">'
                    '<joint name="root" type="free" armature="0.2"/><geom size="0.1" mass="2"/>'
                    '<body name="arm" pos="0.2 0 0"><joint name="shoulder" type="ball" range="0 1.2" damping="0.5" '
                    'frictionloss="0.1"/><geom size="0.05" mass="1"/></body></body></worldbody></mujoco>')
    with pytest.warns(Warning) as record:
        robot = symkin.load(str(path))
    messages = [str(w.message) for w in record]
    physics = next(n for n in robot.notes if "free and ball joints are not modelled" in n)
    assert "root (armature 0.2)" in physics and "shoulder (damping 0.5, frictionloss 0.1)" in physics
    limits = next(n for n in robot.notes if "range of ball joints" in n)
    assert "shoulder (range 1.2 rad)" in limits
    assert physics in messages and limits in messages
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.dof_armature[:6].tolist() == [0.2] * 6 and m.jnt_limited[1]        # what MuJoCo holds
