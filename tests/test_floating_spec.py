"""Spherical and planar joints and a floating base from a spec (``base: floating``, ``type: spherical |
planar``) and from URDF (``floating``, ``planar``), against Pinocchio models assembled independently
(``JointModelFreeFlyer``, ``JointModelSpherical``, ``JointModelPlanar``, ``appendBodyToJoint``) or read
by Pinocchio's own URDF parser; and the errors of bad input."""
from __future__ import annotations

import numpy as np
import pytest

import symkin
from helpers import one_error, run
from symkin.errors import SpecError

pin = pytest.importorskip("pinocchio")

SPEC = """name: sph
convention: dh
base: {floating: true, xyz: [0, 0, 0.5], rpy: [0, 0.2, 0],
       link: {mass: 3.0, com: [0.02, 0, 0.01], inertia: [0.05, 0.06, 0.04, 0.001, 0, 0]}}
gravity: [0, 0, -9.81]
joints:
  - {name: s1, type: spherical, a: 0.3, alpha: 0.2, d: 0.1, theta: 0.1,
     link: {mass: 1.0, com: [-0.15, 0.02, 0], inertia: [0.01, 0.02, 0.02, 0.001, 0, 0]}}
  - {name: q2, type: revolute, a: 0.25, alpha: 0, d: 0, theta: 0,
     link: {mass: 0.7, com: [-0.1, 0, 0.01], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}}
  - {name: p3, type: planar, a: 0.1, alpha: 0.3, d: 0.05, theta: 0,
     link: {mass: 0.5, com: [0.0, 0.1, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}}
"""

PLANAR_URDF = """<robot name="slider">
  <link name="ground"/>
  <link name="cart"><inertial><origin xyz="0.1 0.05 0.02"/><mass value="2.0"/>
    <inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
  <link name="pole"><inertial><origin xyz="0 0 0.4"/><mass value="0.5"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial></link>
  <joint name="base_planar" type="planar"><parent link="ground"/><child link="cart"/>
    <origin xyz="0.2 0 0.1" rpy="0.1 0 0.3"/><axis xyz="0 0 1"/></joint>
  <joint name="hinge" type="revolute"><parent link="cart"/><child link="pole"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>
"""


def _se3(T):
    T = np.asarray(T, dtype=float)
    return pin.SE3(T[:3, :3], T[:3, 3])


def pinocchio_model(robot):
    """The robot's joints as Pinocchio joints, assembled from the model data (placements, inertials)."""
    model = pin.Model()
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    kinds = {"free": pin.JointModelFreeFlyer, "spherical": pin.JointModelSpherical, "planar": pin.JointModelPlanar}
    ids, post = [], []
    for j in robot.joints:
        parent = 0 if j.parent < 0 else ids[j.parent]
        pre = np.asarray(j.pre, dtype=float)
        if j.parent >= 0:
            pre = post[j.parent] @ pre
        if j.type.value in kinds:
            jm = kinds[j.type.value]()
        else:
            axis = np.array(j.axis, dtype=float).ravel()
            jm = pin.JointModelRevoluteUnaligned(*axis)
        jid = model.addJoint(parent, jm, _se3(pre), j.name)
        P = np.asarray(j.post, dtype=float)
        m = float(j.link.mass)
        com = np.array(j.link.com, dtype=float).ravel()
        Ic = np.array(j.link.inertia, dtype=float)
        model.appendBodyToJoint(jid, pin.Inertia(m, com, Ic), _se3(P))
        model.addFrame(pin.Frame(f"{j.name}_body", jid, _se3(P), pin.FrameType.OP_FRAME))
        ids.append(jid)
        post.append(P)
    return model


@pytest.fixture(scope="module")
def spec_robot(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "sph.yaml"
    path.write_text(SPEC)
    return symkin.load(str(path))


def _compare(robot, model, frames, states=3, seed=5):
    data = model.createData()
    rng = np.random.default_rng(seed)
    M, tau, qdd = robot.numeric("M"), robot.numeric("tau", friction=False), robot.numeric("qdd", friction=False)
    # both derivations of the derivatives: the analytical recursions over the joints' columns, and AD in the
    # tangent space
    rnea_d = {m: robot.function("rnea_derivatives", friction=False, method=m) for m in ("analytic", "ad")}
    aba_d = {m: robot.function("aba_derivatives", friction=False, method=m) for m in ("analytic", "ad")}
    for _ in range(states):
        q = robot.random_configuration(rng)
        v, a, t = rng.uniform(-1.5, 1.5, (3, robot.nv))
        Mp = pin.crba(model, data, q)
        assert np.abs(M(q) - (np.triu(Mp) + np.triu(Mp, 1).T)).max() < 1e-10
        assert np.abs(tau(q, v, a) - pin.rnea(model, data, q, v, a)).max() < 1e-10
        assert np.abs(qdd(q, v, t) - pin.aba(model, data, q, v, t)).max() < 1e-9
        dq, dv = (x.copy() for x in pin.computeRNEADerivatives(model, data, q, v, a)[:2])   # data's, reused below
        pin.computeABADerivatives(model, data, q, v, t)
        for m in rnea_d:
            mine = rnea_d[m](q, v, a)
            assert np.abs(np.array(mine[0]) - dq).max() < 1e-9 and np.abs(np.array(mine[1]) - dv).max() < 1e-9, m
            mine = aba_d[m](q, v, t)
            assert np.abs(np.array(mine[0]) - data.ddq_dq).max() < 1e-8, m
            assert np.abs(np.array(mine[1]) - data.ddq_dv).max() < 1e-8, m
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for name, fid in frames:
            assert np.abs(robot.numeric("fk", link=name)(q) - data.oMf[fid].homogeneous).max() < 1e-12
            for fr, rf in (("base", pin.LOCAL_WORLD_ALIGNED), ("space", pin.WORLD), ("body", pin.LOCAL)):
                J = pin.getFrameJacobian(model, data, fid, rf)
                assert np.abs(robot.numeric("jacobian", frame=fr, link=name)(q) - J).max() < 1e-12
        q1 = robot.random_configuration(rng)
        assert np.abs(robot.integrate(q, v) - pin.integrate(model, q, v)).max() < 1e-12
        assert np.abs(robot.difference(q, q1) - pin.difference(model, q, q1)).max() < 1e-12


def test_spec_spherical_planar_floating(spec_robot):
    r = spec_robot
    assert [j.type.value for j in r.joints] == ["free", "spherical", "revolute", "planar"]
    assert (r.nq, r.nv) == (7 + 4 + 1 + 4, 6 + 3 + 1 + 3)
    model = pinocchio_model(r)
    frames = [(lk.name, model.getFrameId(f"{r.joints[lk.joint].name}_body")) for lk in r.links
              if lk.joint >= 0 and np.allclose(np.array(lk.offset, dtype=float), np.eye(4)) and lk.name != "tool"]
    assert len(frames) >= 3
    _compare(r, model, frames)


def test_urdf_planar_joint(tmp_path):
    path = tmp_path / "slider.urdf"
    path.write_text(PLANAR_URDF)
    r = symkin.load(str(path))
    assert [j.type.value for j in r.joints] == ["planar", "revolute"] and (r.nq, r.nv) == (5, 4)
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.linear = np.array(r.gravity, dtype=float).ravel()
    _compare(r, model, [("pole", model.getFrameId("pole")), ("cart", model.getFrameId("cart"))])


def test_urdf_planar_joint_about_another_normal_is_an_error(tmp_path, capsys):
    """URDF's planar joint moves in the plane normal to its <axis>; symkin's (and Pinocchio's, which ignores the
    axis) moves in the x-y plane: an axis 0 1 0 was read as 0 0 1 without a word. One error line; 0 0 1 and no
    <axis> load."""
    path = tmp_path / "slider.urdf"
    for axis in ("0 1 0", "1 0 0", "0 0 -1"):
        path.write_text(PLANAR_URDF.replace('<axis xyz="0 0 1"/></joint>', f'<axis xyz="{axis}"/></joint>'))
        rc, _, err = run(capsys, "eval", str(path), "M", "--q", "0,0,1,0,0")
        assert rc == 2 and "planar joint with the normal" in one_error(err) and "'base_planar'" in err
    path.write_text(PLANAR_URDF.replace('<axis xyz="0 0 1"/></joint>', '</joint>'))
    assert symkin.load(str(path)).nq == 5


def test_spec_errors(tmp_path, capsys):
    bad = SPEC.replace("type: spherical,", "type: spherical, limits: [-1, 1],")
    path = tmp_path / "bad.yaml"
    path.write_text(bad)
    with pytest.raises(SpecError, match=r"joints\[0\].limits: a spherical joint has no limits"):
        symkin.load(str(path))
    rc, _, err = run(capsys, "eval", str(path), "M", "--q", "0")
    assert rc == 2
    one_error(err)
    path.write_text(SPEC.replace("base: {floating: true,", "base: {floating: 2,"))
    with pytest.raises(SpecError, match="base.floating"):
        symkin.load(str(path))
    path.write_text("name: b\nconvention: dh\nbase: flying\njoints:\n  - {name: q1, a: 1, alpha: 0, d: 0, theta: 0}\n")
    with pytest.raises(SpecError, match="'floating'"):
        symkin.load(str(path))


def _relerr(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


def test_planar_joint_motor_inertia_is_a_kinetic_energy(tmp_path):
    """A planar joint's motor inertia ``a`` (set on the model: no loader gives one) is the kinetic energy
    ``a |v|^2 / 2`` of its body-frame velocity (as a free joint's MuJoCo armature): without gravity, the
    same robot as one whose cart carries an extra mass ``a`` at the joint frame's origin and ``a I`` about
    it. ``M``, ``tau`` (with the velocity product ``a w_z (-v_y, v_x)``), ``C``, ``qdd`` and ``dtau_dqd``
    agree, and the regressor's ``Ia`` column carries the product (``Y pi = tau``)."""
    import copy
    import dataclasses
    import sympy as sp
    from symkin.identification import parameters as par
    from symkin.model import Inertial
    path = tmp_path / "slider.urdf"
    path.write_text(PLANAR_URDF)
    base = symkin.load(str(path))
    a = 0.15
    driven, heavy = copy.copy(base), copy.copy(base)
    j0 = base.joints[0]
    driven.joints = [dataclasses.replace(j0, motor_inertia=sp.Float(a))] + base.joints[1:]
    L = j0.link
    m, c = L.mass, L.com
    I_origin = L.inertia + m * ((c.T * c)[0, 0] * sp.eye(3) - c * c.T) + a * sp.eye(3)
    m2, c2 = m + a, m * c / (m + a)
    I_com = I_origin - m2 * ((c2.T * c2)[0, 0] * sp.eye(3) - c2 * c2.T)
    heavy.joints = [dataclasses.replace(j0, link=Inertial(m2, c2, I_com))] + base.joints[1:]
    plain = copy.copy(base)
    for r in (driven, heavy, plain):
        r.gravity = sp.zeros(3, 1)
    base_tau = plain.numeric("tau")
    rng = np.random.default_rng(8)
    f = {name: [r.numeric(name) for r in (driven, heavy)] for name in ("M", "tau", "C", "qdd", "dtau_dqd")}
    Y, pi = driven.numeric("regressor"), par.numeric_values(driven)
    assert len(par.layout(driven).drive[0]) == 4 and par.layout(base).drive[0] == ()
    for _ in range(3):
        q = driven.random_configuration(rng)
        v, acc = rng.uniform(-2, 2, (2, driven.nv))
        for name, (x, y) in f.items():
            args = (q,) if name == "M" else (q, v) if name == "C" else (q, v, acc)
            assert _relerr(x(*args), y(*args)) < 1e-12, name
        tau = np.ravel(f["tau"][0](q, v, acc))
        rigid = np.ravel(base_tau(q, v, acc))
        product = a * np.array([-v[2] * v[1], v[2] * v[0], 0.0])        # a w_z (-v_y, v_x), in closed form
        assert _relerr(tau[:3] - rigid[:3], a * acc[:3] + product) < 1e-12 and np.abs(product).max() > 1e-2
        assert _relerr(tau[3:], rigid[3:]) < 1e-12
        assert _relerr(Y(q, v, acc) @ pi, tau) < 1e-12
