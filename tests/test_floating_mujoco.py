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


def mujoco_state(robot, m, d, q, v):
    """MuJoCo's data at symkin's ``(q, v)`` (the conventions converted: :func:`to_mujoco`, ``qvel = P v``),
    forwarded: ``(P, mj_fullM)``."""
    d.qpos[:] = to_mujoco(robot, m, q)
    P = velocity_map(robot, q)
    d.qvel[:] = P @ v
    mujoco.mj_forward(m, d)
    Mmj = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, Mmj)
    return P, Mmj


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
        P, Mmj = mujoco_state(robot, m, d, q, v)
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
    """MuJoCo's own test model (five free bodies, a ball joint, hinges, a slide): nq, nv and the whole M
    (mj_fullM: the armature of every dof, the ball joint's wheel_0 too) and tau with the damping
    (mj_rne, which has neither, plus ``dof_armature * qacc`` and mj_passive's damping force ``qfrc_damper``;
    its springs are not modelled, a warning says so, and its frictionloss is 0)."""
    path = Path(mujoco.__file__).parent / "testdata" / "model.xml"
    if not path.is_file():
        pytest.skip("mujoco's testdata/model.xml is not there")
    with pytest.warns(Warning, match="stiffness") as record:
        robot = symkin.load(str(path))
    assert not any("free and ball" in str(w.message) or "free joints" in str(w.message) for w in record)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert (robot.nq, robot.nv) == (m.nq, m.nv)
    assert sum(j.type.value == "free" for j in robot.joints) == 5
    assert "head_free" in robot.joint_names                 # the unnamed free joint of body 'head'
    assert not np.any(m.dof_frictionloss) and np.any(m.dof_armature[[m.jnt_dofadr[m.joint("wheel_0").id]]])
    M, tau = robot.numeric("M"), robot.numeric("tau")
    for q, v, a in states(robot, 2):
        P, Mmj = mujoco_state(robot, m, d, q, v)
        assert np.abs(M(q) - P.T @ Mmj @ P).max() < 1e-9 * max(1, np.abs(Mmj).max())
        d.qacc[:] = P @ a + free_bias(robot, q, v)
        out = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 1, out)
        out -= d.qfrc_gravcomp          # the head's gravcomp="0.5": symkin's g holds it, MuJoCo's passive forces
        want = P.T @ (out + m.dof_armature * d.qacc - d.qfrc_damper)
        assert np.abs(tau(q, v, a).ravel() - want).max() < 1e-9 * max(1.0, np.abs(want).max())


DRIVE = Path(__file__).parent / "data" / "mjcf" / "floating_ball_drive.xml"


@pytest.fixture(scope="module")
def driven():
    robot = symkin.load(str(DRIVE))          # nothing unmodelled: no warning
    m = mujoco.MjModel.from_xml_path(str(DRIVE))
    return robot, m, mujoco.MjData(m)


def test_drives_of_free_and_ball_joints_read(driven):
    """The free joint's armature and damping, the ball joint's armature, damping and frictionloss, as MuJoCo
    compiled them."""
    robot, m, _ = driven
    assert not any("not modelled" in n for n in robot.notes)
    j = {jt.name: jt for jt in robot.joints}
    assert (float(j["root"].motor_inertia), float(j["root"].viscous), float(j["root"].coulomb)) == (0.2, 0.7, 0)
    assert (float(j["shoulder"].motor_inertia), float(j["shoulder"].viscous), float(j["shoulder"].coulomb)) \
        == (0.03, 0.5, 0.1)
    assert m.dof_damping[:6].tolist() == [0.7] * 6 and m.dof_armature[:9].tolist() == [0.2] * 6 + [0.03] * 3


def _coulomb(robot, m, v):
    """symkin's Coulomb term ``fc sign(v_k)`` per dof (MuJoCo's frictionloss is a constraint force of its
    solver, outside mj_rne and mj_passive: compared in closed form)."""
    return m.dof_frictionloss * np.sign(v)


def test_drives_vs_mujoco(driven):
    """``M`` = mj_fullM (armature on the free joint's six dofs, the ball's three and the hinges) and
    ``tau`` = mj_rne + ``dof_armature * qacc`` - ``qfrc_passive`` (the damping ``-b qvel``; on the free
    joint ``-b v_world``, i.e. ``-b v_body`` in symkin's velocity; the free joint's armature term
    ``a d(qvel)/dt`` is ``a (v_dot + w x v_body)`` in symkin's) + the ball's Coulomb term, at a turned
    base; the regressor ``Y pi = tau``; ``qdd`` (LDL and ABA) inverts ``tau``; ``C v + g`` is the bias and
    ``Mdot - 2C`` is skew; ``dtau_dqd`` and ``dqdd_dqd`` = finite differences in ``v``."""
    from symkin.identification import parameters as par
    robot, m, d = driven
    M, tau, qdd = robot.numeric("M"), robot.numeric("tau"), robot.numeric("qdd")
    qdd_aba, C, g = robot.numeric("qdd", method="aba"), robot.numeric("C"), robot.numeric("g")
    rigid = robot.numeric("tau", friction=False)
    Y, pi = robot.numeric("regressor"), par.numeric_values(robot)
    dtau, dqdd = robot.numeric("dtau_dqd"), robot.numeric("dqdd_dqd")
    lay = par.layout(robot)
    assert all(len(lay.drive[k]) == 4 for k in range(4))     # the free joint has its damping: a drive
    for q, v, a in states(robot):
        assert np.abs(velocity_map(robot, q)[:3, :3] - np.eye(3)).max() > 0.1    # the base turned
        P, Mmj = mujoco_state(robot, m, d, q, v)
        assert np.abs(M(q) - P.T @ Mmj @ P).max() < TOL
        d.qacc[:] = P @ a + free_bias(robot, q, v)
        out = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 1, out)
        want = P.T @ (out + m.dof_armature * d.qacc - d.qfrc_passive) + _coulomb(robot, m, v)
        got = tau(q, v, a).ravel()
        assert np.abs(got - want).max() < TOL * max(1.0, np.abs(want).max())
        assert np.abs(Y(q, v, a) @ pi - got).max() < TOL * max(1.0, np.abs(got).max())
        assert np.abs(qdd(q, v, got).ravel() - a).max() < 1e-9
        assert np.abs(qdd_aba(q, v, got).ravel() - a).max() < 1e-9
        bias = rigid(q, v, np.zeros(robot.nv)).ravel()
        assert np.abs((C(q, v) @ v).ravel() + g(q).ravel() - bias).max() < TOL * max(1.0, np.abs(bias).max())
        h = 1e-6
        Mdot = (M(robot.integrate(q, h * v)) - M(robot.integrate(q, -h * v))) / (2 * h)
        W = Mdot - 2 * C(q, v)
        assert np.abs(W + W.T).max() < 1e-6
        fd = np.column_stack([(tau(q, v + h * e, a) - tau(q, v - h * e, a)).ravel() / (2 * h) for e in np.eye(robot.nv)])
        assert np.abs(dtau(q, v, a) - fd).max() < 1e-6
        fd = np.column_stack([(qdd(q, v + h * e, got) - qdd(q, v - h * e, got)).ravel() / (2 * h)
                              for e in np.eye(robot.nv)])
        assert np.abs(dqdd(q, v, got) - fd).max() < 1e-6


def test_drive_base_parameters(driven):
    """The four drive parameters of each joint (the free and ball joints' shared by their dofs) are
    identifiable on top of the rigid-body base parameters, and ``Y_b pi_b = tau``."""
    robot, _, _ = driven
    inertial = robot.base_parameters(numeric=True, friction=False, rotor=False)
    full = robot.base_parameters(numeric=True)
    assert full.count == inertial.count + 4 * 4
    assert {"IA1", "FV1", "FC1", "OFF1", "IA2", "FV2", "FC2"} <= set(full.names)
    Yb, pib, tau = robot.numeric("base_regressor"), full.numeric_values(), robot.numeric("tau")
    for q, v, a in states(robot, 2):
        want = tau(q, v, a).ravel()
        assert np.abs(Yb(q, v, a) @ pib - want).max() < TOL * max(1.0, np.abs(want).max())


def test_free_joint_frictionloss_not_modelled(tmp_path):
    """A free joint's frictionloss (MuJoCo's acts on each world-frame component of the linear velocity)
    is not modelled: a warning and a note naming the joint and the value; a ball joint's range likewise.
    The free joint's armature and the ball joint's damping and frictionloss are modelled: not in the notes."""
    path = tmp_path / "held.xml"
    path.write_text('<mujoco><compiler angle="radian"/><worldbody><body name="torso" pos="0 0 1">'
                    '<joint name="root" type="free" armature="0.2" frictionloss="0.05"/>'
                    '<geom type="box" size="0.1 0.2 0.15" mass="2"/>'
                    '<body name="arm" pos="0.2 0 0"><joint name="shoulder" type="ball" range="0 1.2" damping="0.5" '
                    'frictionloss="0.1"/><geom size="0.05" mass="1"/></body></body></worldbody></mujoco>')
    with pytest.warns(Warning) as record:
        robot = symkin.load(str(path))
    messages = [str(w.message) for w in record]
    physics = next(n for n in robot.notes if "frictionloss of free joints is not modelled" in n)
    assert "root (frictionloss 0.05)" in physics and "shoulder" not in physics and "armature 0.2" not in physics
    limits = next(n for n in robot.notes if "range of ball joints" in n)
    assert "shoulder (range 1.2 rad)" in limits
    assert physics in messages and limits in messages
    m = mujoco.MjModel.from_xml_path(str(path))
    assert m.dof_frictionloss[:6].tolist() == [0.05] * 6 and m.jnt_limited[1]        # what MuJoCo holds
    j = {jt.name: jt for jt in robot.joints}
    assert (float(j["root"].motor_inertia), float(j["root"].coulomb)) == (0.2, 0)
    assert (float(j["shoulder"].viscous), float(j["shoulder"].coulomb)) == (0.5, 0.1)
