"""MJCF files against MuJoCo itself on the same file: ``mj_fullM`` (M, armature on its diagonal),
``qfrc_bias`` (C qd + g; g at qd = 0), ``M qdd + qfrc_bias`` (tau), the solve of the same (qdd),
``mj_kinematics`` poses of every body and site, and ``mj_jacBody``/``mj_jacSite`` (the base-frame
Jacobian), at seeded random states. Tolerance 1e-9 relative to max(1, |reference|).

Models: mujoco's own ``testdata/model.xml`` (shipped in the wheel: default classes, euler frames,
several joints in one body, inertia from geoms and a mesh, free and ball joints), once to its
slide-and-hinge body and once from its free-floating ``head`` (``--base head``) with three legs as
tips and the ball joint locked at its reference; and two files written for these tests
(``tests/data/mjcf``): ``classes_arm.xml`` (nested defaults, childclass, quat/euler/axisangle/xyaxes/
zaxis frames in degrees with eulerseq, anchors, ref, armature, damping, frictionloss, fullinertia,
a site tool frame, two branches) and ``geoms_pendulum.xml`` (radians, inertia from geoms, a slide
joint, a welded body). Joints off the chains are locked at 0 in symkin, and MuJoCo is given the
same values; the compared rows and columns are those of the modelled joints (the locked dofs of
MuJoCo's model are held still: qvel = qacc = 0).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import symkin
from symkin.cli import main

mujoco = pytest.importorskip("mujoco")

DATA = Path(__file__).parent / "data" / "mjcf"
MUJOCO_MODEL = Path(mujoco.__file__).parent / "testdata" / "model.xml"
REL = 1e-9

CASES = {
    "classes_arm": (DATA / "classes_arm.xml", {}),
    "classes_arm_tool": (DATA / "classes_arm.xml", {"tip": "tool,side_tip"}),
    "geoms_pendulum": (DATA / "geoms_pendulum.xml", {}),
    "mujoco_slider": (MUJOCO_MODEL, {"tip": "body9"}),
    "mujoco_legs": (MUJOCO_MODEL, {"base": "head", "tip": "knee,wheel_1,wheel_2"}),
}


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _case(name):
    path, options = CASES[name]
    if not path.is_file():
        pytest.skip(f"{path} is not there")
    with pytest.warns() if name.startswith("mujoco") else _nothing():
        robot = symkin.load(str(path), **options)
    return path, robot


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def _mujoco_state(m, robot, q):
    """qpos: the reference, symkin's q on its joints, the locked 1-DoF joints at 0 clipped into range."""
    qpos = m.qpos0.copy()
    for j in range(m.njnt):
        if m.jnt_type[j] in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            lo, hi = m.jnt_range[j] if m.jnt_limited[j] else (-np.inf, np.inf)
            qpos[m.jnt_qposadr[j]] = min(max(0.0, lo), hi)
    dofs = []
    for k, name in enumerate(robot.joint_names):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            j = int(name[len("joint"):])           # an unnamed joint: symkin calls it joint<id>
        qpos[m.jnt_qposadr[j]] = q[k]
        dofs.append(int(m.jnt_dofadr[j]))
    return qpos, np.array(dofs)


def _base_pose(m, d, robot):
    if robot.base_link == "world":
        return np.eye(4)
    return _pose(d.xpos[m.body(robot.base_link).id], d.xmat[m.body(robot.base_link).id])


def _pose(p, R):
    T = np.eye(4)
    T[:3, :3] = np.asarray(R).reshape(3, 3)
    T[:3, 3] = p
    return T


@pytest.mark.parametrize("name", list(CASES))
def test_dynamics_and_kinematics_equal_mujoco(name):
    path, robot = _case(name)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    f = {k: robot.numeric(k) for k in ("M", "g", "C")}
    f["tau"] = robot.numeric("tau", friction=False)
    f["qdd"] = robot.numeric("qdd", friction=False)
    rng = np.random.default_rng(2024)
    lo = np.maximum(np.array(robot.lower), -2.5)
    hi = np.minimum(np.array(robot.upper), 2.5)
    for _ in range(3):
        q = rng.uniform(lo, hi)
        qd, qdd = rng.uniform(-1.5, 1.5, (2, robot.n))
        qpos, dofs = _mujoco_state(m, robot, q)
        sel = np.ix_(dofs, dofs)
        d.qpos[:] = qpos
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        try:
            mujoco.mj_fullM(m, d, M)        # MuJoCo 3.3+: (model, data, dst)
        except TypeError:
            mujoco.mj_fullM(m, M, d.qM)     # earlier: (model, dst, qM)
        g = d.qfrc_bias[dofs].copy()
        assert _rel(f["M"](q), M[sel]) < REL
        assert _rel(f["g"](q), g) < REL
        d.qvel[dofs] = qd
        mujoco.mj_forward(m, d)
        bias = d.qfrc_bias[dofs].copy()
        assert _rel(f["C"](q, qd) @ qd, bias - g) < REL
        tau = M[sel] @ qdd + bias
        assert _rel(f["tau"](q, qd, qdd), tau) < REL
        assert _rel(f["qdd"](q, qd, tau), qdd) < 1e-8
        # poses and base-frame Jacobians of every named frame (bodies and sites)
        B = np.linalg.inv(_base_pose(m, d, robot))
        for link in robot.links:
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, link.name)
            s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, link.name.removesuffix("_site"))
            jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            if b >= 0 and not link.name.endswith("_site"):
                T = _pose(d.xpos[b], d.xmat[b])
                mujoco.mj_jacBody(m, d, jacp, jacr, b)
            elif s >= 0:
                T = _pose(d.site_xpos[s], d.site_xmat[s])
                mujoco.mj_jacSite(m, d, jacp, jacr, s)
            else:
                continue
            assert _rel(robot.numeric("fk", link=link.name)(q), B @ T) < REL, link.name
            J = np.vstack([B[:3, :3] @ jacp, B[:3, :3] @ jacr])[:, dofs]
            assert _rel(robot.numeric("jacobian", link=link.name)(q), J) < REL, link.name


def test_what_the_loader_reads():
    """Names, joint order (MuJoCo's dof order), limits in radians, friction and armature, gravity."""
    _, r = _case("classes_arm")
    assert r.joint_names == ["j1", "j2", "j3", "j3b", "d4", "s1"] and r.tips == ["slider", "side_tip"]
    j = {x.name: x for x in r.joints}
    assert (float(j["j1"].motor_inertia), float(j["j1"].viscous), float(j["j1"].coulomb)) == (0.1, 1.5, 0.3)
    assert (float(j["j3"].motor_inertia), float(j["j3"].viscous), float(j["j3"].coulomb)) == (0.01, 0.05, 0.02)
    assert float(j["d4"].viscous) == 8 and (j["d4"].lower, j["d4"].upper) == (-0.1, 0.25)
    assert j["s1"].lower == pytest.approx(-np.pi / 4, abs=1e-15)
    assert float(j["s1"].motor_inertia) == 0.1          # childclass "big" reaches the nested body "side"
    assert "tool" in r.link_names and "pedestal" in r.link_names
    assert r.convention.value == "mjcf"
    _, p = _case("geoms_pendulum")
    assert [float(x) for x in p.gravity] == [0, -1.5, -9.7]


def test_free_and_ball_joints_on_a_chain_are_modelled(capsys):
    """MuJoCo's test model floats (five free joints, one ball joint); tests/test_floating_mujoco.py
    checks its dynamics against MuJoCo."""
    if not MUJOCO_MODEL.is_file():
        pytest.skip("mujoco's testdata/model.xml is not there")
    assert main(["eval", str(MUJOCO_MODEL), "M", "--q", "0", "--base", "head", "--tip", "wheel_0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("error: ") and "nq" in err[-1]


def test_mjcf_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text('<mujoco><worldbody><body><joint type="hinge" range="1 -1" limited="true"/>'
                   '<geom size="0.1"/></body></worldbody></mujoco>')
    assert main(["eval", str(bad), "M", "--q", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "MuJoCo cannot compile it" in err
    no_model = tmp_path / "x.xml"
    no_model.write_text("<sdf/>")
    assert main(["eval", str(no_model), "M", "--q", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: ")


def test_without_mujoco_installed_one_line_says_how(monkeypatch, capsys):
    import sys
    monkeypatch.setitem(sys.modules, "mujoco", None)
    assert main(["eval", str(DATA / "classes_arm.xml"), "M", "--q", "0,0,0,0,0,0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'symkin[mujoco]'" in err
