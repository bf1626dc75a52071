"""MuJoCo Menagerie's Unitree Go2 (quadruped, 12 hinges) and H1 (humanoid, 19 hinges) on their free
joints, loaded by ``symkin.load`` from the mesh-free copies in tests/data/mjcf (each file says what was
stripped and why), against MuJoCo itself on the same files: ``M`` vs ``mj_fullM``, the bias ``h(q, v)``
(``tau`` at zero acceleration) vs ``mj_rne``, the poses of a few bodies vs ``xpos``/``xquat``, their
Jacobians vs ``mj_jac``; and ``symkin eval`` of the Go2's ``tau`` once through the CLI.

The conventions differ and are converted here, explicitly (docs/conventions.md):

* quaternions: MuJoCo stores ``[w, x, y, z]`` (``qpos``, ``xquat``), symkin (Pinocchio) ``[x, y, z, w]``;
* the free joint's velocity: MuJoCo's ``qvel`` is ``[v_world; w_body]``, symkin's ``v`` is
  ``[v_body; w_body]`` (the base's own frame): ``qvel = P v`` with ``P = diag(R, I, ...)``, so
  ``M = P^T M_mj P`` and ``tau = P^T tau_mj``; symkin's zero acceleration is MuJoCo's
  ``qacc = dP/dt v = [R (w x v_body); 0]``, which is what ``mj_rne`` is given for the bias;
* ``mj_jac`` gives the world-axes Jacobian of a point in ``qvel`` coordinates: ``J_mj P`` is symkin's
  ``frame="base"`` (Pinocchio's LOCAL_WORLD_ALIGNED) Jacobian of the body's origin, ``R^T J_mj P`` its
  ``frame="body"`` (LOCAL) one.

Both sides include the joints' armature in ``M`` (MuJoCo adds ``dof_armature`` to ``mj_fullM``, symkin
reads it as the motor inertia); ``mj_rne`` has neither armature nor the passive forces (damping,
frictionloss), so ``tau`` is evaluated without friction and at zero acceleration. Three (poses: two) seeded random
states per robot (free-joint position and quaternion, joints within their ranges, velocities in
[-1.5, 1.5]); tolerance 1e-10 (relative to the largest entry for M and the bias, observed 3e-16;
absolute for poses and Jacobians, observed 2e-15).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import symkin
from helpers import one_error, run
from symkin.engines import NUMPY
from symkin.joints import quaternion_matrix
from test_floating_mujoco import free_bias, to_mujoco, velocity_map

mujoco = pytest.importorskip("mujoco")

DATA = Path(__file__).parent / "data" / "mjcf"
#: robot -> (file, its free-joint body, bodies whose pose and Jacobian are compared)
ROBOTS = {"go2": ("unitree_go2_nomesh.xml", "base", ("base", "FL_calf", "RR_thigh")),
          "h1": ("unitree_h1_nomesh.xml", "pelvis", ("pelvis", "left_ankle_link", "right_elbow_link"))}
TOL = 1e-10


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def model(request):
    file, base, bodies = ROBOTS[request.param]
    path = DATA / file
    robot = symkin.load(str(path))
    m = mujoco.MjModel.from_xml_path(str(path))
    return request.param, path, robot, m, mujoco.MjData(m), base, bodies


def _states(robot, seed, count=3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield robot.random_configuration(rng), rng.uniform(-1.5, 1.5, robot.nv)


def _at(robot, m, d, q, v):
    """MuJoCo's data at symkin's (q, v), positions and velocities propagated; the map P (qvel = P v)."""
    d.qpos[:] = to_mujoco(robot, m, q)
    P = velocity_map(robot, q)
    d.qvel[:] = P @ v
    mujoco.mj_forward(m, d)
    return P


def test_the_free_joint_is_the_floating_base(model):
    name, _, robot, m, _, base, _ = model
    assert (robot.nq, robot.nv) == (m.nq, m.nv) == {"go2": (19, 18), "h1": (26, 25)}[name]
    assert robot.coordinates[0].type.value == "free" and robot.joint_names[0] == f"{base}_free"
    hinges = [m.joint(j).name for j in range(1, m.njnt)]
    assert robot.joint_names[1:] == hinges
    # the neutral configuration: MuJoCo's qpos0 (the body's position; w = 1 first in MuJoCo, last in symkin)
    q0 = robot.neutral()
    assert np.allclose(q0[3:7], [0, 0, 0, 1]) and np.allclose(to_mujoco(robot, m, q0)[3:7], [1, 0, 0, 0])


def test_mass_matrix_and_bias(model):
    name, _, robot, m, d, _, _ = model
    M, tau = robot.numeric("M"), robot.numeric("tau", friction=False)
    for q, v in _states(robot, 25):
        P = _at(robot, m, d, q, v)
        Mmj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, Mmj)
        want = P.T @ Mmj @ P
        assert np.abs(M(q) - want).max() < TOL * np.abs(want).max(), name
        d.qacc[:] = free_bias(robot, q, v)          # symkin's zero acceleration, in MuJoCo's qacc
        bias = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 1, bias)
        h = tau(q, v, np.zeros(robot.nv))
        assert np.abs(h - P.T @ bias).max() < TOL * np.abs(bias).max(), name


def test_body_poses_and_jacobians(model):
    name, _, robot, m, d, _, bodies = model
    for q, v in _states(robot, 26, 2):
        _at(robot, m, d, q, v)
        P = velocity_map(robot, q)
        for body in bodies:
            b = m.body(body).id
            T = robot.numeric("fk", link=body)(q)
            assert np.abs(T[:3, 3] - d.xpos[b]).max() < TOL, (name, body)
            w, x, y, z = d.xquat[b]                  # MuJoCo: w first; symkin's quaternion: w last
            R = np.asarray(quaternion_matrix(NUMPY, x, y, z, w), dtype=float)
            assert np.abs(T[:3, :3] - R).max() < TOL, (name, body)
            jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jac(m, d, jacp, jacr, d.xpos[b], b)
            J_world = np.vstack([jacp, jacr]) @ P
            J_base = robot.numeric("jacobian", frame="base", link=body)(q)
            assert np.abs(J_base - J_world).max() < TOL, (name, body)
            J_body = robot.numeric("jacobian", frame="body", link=body)(q)
            local = np.kron(np.eye(2), R.T) @ J_world
            assert np.abs(J_body - local).max() < TOL, (name, body)


def test_cli_eval_of_the_go2(capsys):
    """``symkin eval unitree_go2_nomesh.xml tau --q ... --qd ... --qdd ...`` (q with the base's
    quaternion x, y, z, w) against MuJoCo's inverse dynamics (mj_rne with the converted acceleration,
    plus the armature, which mj_rne leaves out) and symkin's own Python value."""
    path = DATA / ROBOTS["go2"][0]
    robot = symkin.load(str(path))
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(27)
    q = robot.random_configuration(rng)
    v, a = rng.uniform(-1.5, 1.5, (2, robot.nv))
    text = lambda x: ",".join(repr(float(e)) for e in x)       # noqa: E731
    rc, out, err = run(capsys, "eval", str(path), "tau", "--q", text(q), "--qd", text(v), "--qdd", text(a),
                       "--no-friction", "--json")
    assert rc == 0, err
    result = json.loads(out)
    assert (result["nq"], result["nv"]) == (19, 18)
    got = np.asarray(result["value"], dtype=float).ravel()
    P = _at(robot, m, d, q, v)
    d.qacc[:] = P @ a + free_bias(robot, q, v)
    rne = np.zeros(m.nv)
    mujoco.mj_rne(m, d, 1, rne)
    want = P.T @ rne + m.dof_armature * a
    assert np.abs(got - want).max() < TOL * np.abs(want).max()
    np.testing.assert_allclose(got, robot.numeric("tau", friction=False)(q, v, a).ravel(), rtol=0, atol=1e-12)


def test_cli_degrees_and_limit_warnings_on_the_free_joint(capsys):
    """``--q`` of the Go2 holds nq = 19 entries: ``--degrees`` converts the twelve hinges (the base position and
    quaternion as given), the joint-limit warning names each hinge outside its range with that range, and a
    q of nv = 18 entries is the length error alone. ``--degrees`` was ignored without a word (the conversion,
    the limit and the 'degrees?' warnings looked for robot.n = 18 entries), and an 18-entry q was warned about
    with the names and limits shifted."""
    path = DATA / ROBOTS["go2"][0]
    robot = symkin.load(str(path))
    base = [0.1, -0.2, 0.3, 0.0, 0.0, 0.6, 0.8]
    hinges_deg = np.tile([10.0, 40.0, -90.0], 4)
    text = lambda x: ",".join(repr(float(e)) for e in x)       # noqa: E731
    rc, out, err = run(capsys, "eval", str(path), "fk", "--link", "FL_calf", "--q", text(base + list(hinges_deg)),
                       "--degrees", "--json")
    assert rc == 0 and "warning" not in err, err
    want = robot.numeric("fk", link="FL_calf")(np.r_[base, np.radians(hinges_deg)])
    assert np.abs(np.asarray(json.loads(out)["value"]) - want).max() < 1e-12
    assert np.abs(robot.numeric("fk", link="FL_calf", deg=True)(np.r_[base, hinges_deg]) - want).max() < 1e-12
    rc, _, err = run(capsys, "eval", str(path), "M", "--q", text(base + [0.1] * 12))
    assert rc == 0 and err.count("warning:") == 1
    calves = [f"{leg}_calf_joint = 0.1 outside [-2.7227, -0.83776] rad" for leg in ("FL", "FR", "RL", "RR")]
    assert all(c in err for c in calves) and "hip" not in err and "thigh" not in err, err
    rc, _, err = run(capsys, "eval", str(path), "M", "--q", text([0.1] * 18))
    assert rc == 2 and "nq = 19" in one_error(err)
