"""The built-in robots (``symkin/robots/*.yaml``) against textbooks, Corke's model and the URDFs.

Numbers the tests rely on, and where they come from:

* panda: Franka's modified-DH frames ARE the URDF link frames, so FK of every link frame and
  of the flange (``panda_link8``) must equal Pinocchio's on example-robot-data's panda.urdf to
  1e-12 (both compute with doubles from the same decimal constants; observed ~1e-16), and the
  link inertials must be the URDF's (1e-12; they were copied by bench/tools/make_inertials.py).
* ur5: the UR DH frames differ from the URDF's by constant transforms. With ``T_urdf(q)`` the
  pose of ``tool0`` in the URDF root ``base_link`` (Pinocchio) and ``T_dh(q)`` the built-in's
  FK::

      T_urdf(q) = B T_dh(q) E,   B = Rz(pi)   (the URDF's own `base` link is DH frame 0),
                                 E = I        (DH frame 6 is `tool0`, the flange).

  Checked to 1e-9: the URDF writes pi/2 as 1.57079632679 (5e-12 rad off), which moves the
  tool by ~1e-11 m; 1e-9 leaves margin and still catches any real mismatch (>= 1e-5 m).
* puma560: FK at q = 0 and at Corke's ``qr`` worked out by hand from the DH table.
* planar3r, scara, stanford: Spong's closed forms.
* every DH built-in: M(q) and g(q) equal those of a Pinocchio model built in the test from the
  spec's own DH table, inertials, motors and gravity (so the specs mean what the DH convention
  and Corke's link-frame COM/inertia convention say); 1e-10.
"""
from __future__ import annotations

import io
import json
import math
import xml.etree.ElementTree as ET
from contextlib import redirect_stdout

import numpy as np
import pytest
import sympy as sp

import symkin
from symkin.cli import main
from symkin.io import builtin_names

from robot_data import urdf

EXPECTED = {  # name: (convention, dof)
    "planar2r": ("dh", 2),
    "planar3r": ("dh", 3),
    "scara": ("dh", 4),
    "stanford": ("dh", 6),
    "puma560": ("dh", 6),
    "ur5": ("dh", 6),
    "panda": ("mdh", 7),
    "panda_hand": ("mdh", 7),
    "fourbar": ("dh", 3),          # closed loops (tests/test_constraints.py, tests/test_parallel_robots.py)
    "fivebar": ("poe", 4),
    "delta": ("poe", 12),
}

RNG_SEED = 20261213


@pytest.fixture(scope="module")
def robots():
    return {name: symkin.load(name) for name in EXPECTED}


def _frames(robot, q):
    """[T_world_1, ..., T_world_n, T_world_tool] as NumPy 4x4 arrays (CasADi ``frames``)."""
    F = np.array(robot.function("frames")(q))
    return [F[:, 4 * i:4 * i + 4] for i in range(robot.n + 1)]


def _random_q(robot, rng):
    lo = np.array([max(v, -math.pi) for v in robot.lower])
    hi = np.array([min(v, math.pi) for v in robot.upper])
    return rng.uniform(lo, hi)


def _rz(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _chain_only_urdf(path, tip):
    """URDF text keeping only the links/joints from the root to ``tip`` (drops e.g. the Panda hand,
    which Pinocchio would otherwise merge into link 7)."""
    root = ET.fromstring(path.read_text())
    parent_of = {j.find("child").get("link"): (j.find("parent").get("link"), j) for j in root.findall("joint")}
    keep_links, keep_joints, link = {tip}, set(), tip
    while link in parent_of:
        link, joint = parent_of[link]
        keep_links.add(link)
        keep_joints.add(id(joint))
    for el in list(root):
        if (el.tag == "link" and el.get("name") not in keep_links) or \
                (el.tag == "joint" and id(el) not in keep_joints) or el.tag in ("transmission", "gazebo"):
            root.remove(el)
    return ET.tostring(root, encoding="unicode")


def _pinocchio(relpath, tip):
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromXML(_chain_only_urdf(urdf(relpath), tip))
    return pin, model, model.createData()


def _dynamics(robot, quantity):
    return robot.function(quantity)


# ----------------------------------------------------------------------------
# every built-in


def test_the_builtins_are_exactly_the_expected_ones():
    assert set(builtin_names()) == set(EXPECTED)


def test_symkin_robots_lists_name_convention_dof():
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["robots"]) == 0
    rows = {line.split()[0]: tuple(line.split()[1:]) for line in out.getvalue().splitlines() if line.strip()}
    assert rows == {name: (conv, str(n)) for name, (conv, n) in EXPECTED.items()}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_loads_with_values_limits_and_inertials(robots, name):
    r = robots[name]
    conv, n = EXPECTED[name]
    assert (r.convention.value, r.n) == (conv, n)
    # every parameter has a value, so `symkin eval` works with no --param
    assert r.free_parameters == []
    # ... and the lengths stay symbols in symbolic output
    consts = set().union(*(j.pre.free_symbols | j.post.free_symbols | j.twist.free_symbols for j in r.joints),
                         r.tool.free_symbols, *(c.a_offset.free_symbols | c.b_offset.free_symbols
                                                for c in r.constraints))
    assert consts and consts <= set(r.parameters)
    for j in r.joints:
        assert j.lower is not None and j.upper is not None and j.lower < j.upper, j.name
        # twist angles are exact multiples of pi/2 (written pi/2, never 1.5708)
        if "alpha" in j.table:
            alpha = j.table["alpha"]
            assert (2 * alpha / sp.pi).is_integer, (j.name, alpha)
    assert sum(float(j.link.mass.subs(r.parameter_values)) for j in r.joints) > 0


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_fk_rotation_is_orthonormal(robots, name):
    r = robots[name]
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        for T in _frames(r, _random_q(r, rng)):
            R = T[:3, :3]
            np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
            assert abs(np.linalg.det(R) - 1) < 1e-12
            np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_mass_matrix_is_symmetric_positive_definite(robots, name):
    r = robots[name]
    M = _dynamics(r, "M")
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        Mq = np.array(M(_random_q(r, rng)))
        np.testing.assert_allclose(Mq, Mq.T, atol=1e-12)
        assert np.linalg.eigvalsh(Mq).min() > 0


# ----------------------------------------------------------------------------
# textbook closed forms


def is_zero_matrix(diff):
    """Every entry of ``diff`` is identically 0: its trigonometric polynomial, the sines and cosines of
    sums expanded, is 0 term by term (exact, and milliseconds where SymPy's simplify takes a second),
    or else SymPy's simplify makes it 0."""
    expanded = diff.applyfunc(lambda e: sp.expand(sp.expand_trig(e)))
    return all(x == 0 for x in expanded) or sp.simplify(expanded) == sp.zeros(*diff.shape)


def test_planar3r_fk_has_c123_entries(robots):
    r = robots["planar3r"]
    T = sp.simplify(r.forward_kinematics())
    q1, q2, q3 = r.q
    a1, a2, a3 = (r.symbol(k) for k in ("a1", "a2", "a3"))
    c = lambda e: sp.cos(e)  # noqa: E731
    s = lambda e: sp.sin(e)  # noqa: E731
    expected = sp.Matrix([
        [c(q1 + q2 + q3), -s(q1 + q2 + q3), 0, a1 * c(q1) + a2 * c(q1 + q2) + a3 * c(q1 + q2 + q3)],
        [s(q1 + q2 + q3), c(q1 + q2 + q3), 0, a1 * s(q1) + a2 * s(q1 + q2) + a3 * s(q1 + q2 + q3)],
        [0, 0, 1, 0],
        [0, 0, 0, 1]])
    assert T.has(sp.cos(q1 + q2 + q3))
    assert is_zero_matrix(T - expected)


def test_scara_fk_is_spongs_closed_form(robots):
    r = robots["scara"]
    q1, q2, q3, q4 = r.q
    a1, a2, d4 = (r.symbol(k) for k in ("a1", "a2", "d4"))
    c12, s12, c4, s4 = sp.cos(q1 + q2), sp.sin(q1 + q2), sp.cos(q4), sp.sin(q4)
    expected = sp.Matrix([  # Spong, Hutchinson & Vidyasagar, T_0^4 of the SCARA example
        [c12 * c4 + s12 * s4, -c12 * s4 + s12 * c4, 0, a1 * sp.cos(q1) + a2 * c12],
        [s12 * c4 - c12 * s4, -c12 * c4 - s12 * s4, 0, a1 * sp.sin(q1) + a2 * s12],
        [0, 0, -1, -q3 - d4],
        [0, 0, 0, 1]])
    assert is_zero_matrix(r.forward_kinematics() - expected)
    assert [j.type.value for j in r.joints] == ["revolute", "revolute", "prismatic", "revolute"]


def test_stanford_has_its_prismatic_joint_and_spongs_fk(robots):
    r = robots["stanford"]
    assert [j.type.value for j in r.joints] == ["revolute", "revolute", "prismatic",
                                                 "revolute", "revolute", "revolute"]
    lo, hi = r.joints[2].lower, r.joints[2].upper
    assert (lo, hi) == pytest.approx((12 * 0.0254, 50 * 0.0254))
    q1, q2, d3, q4, q5, q6 = r.q
    d2, d6 = r.symbol("d2"), r.symbol("d6")
    c, s = sp.cos, sp.sin
    # Spong, Hutchinson & Vidyasagar, the Stanford manipulator's T_0^6 (third column and position)
    r13 = c(q1) * c(q2) * c(q4) * s(q5) + c(q1) * c(q5) * s(q2) - s(q1) * s(q4) * s(q5)
    r23 = s(q1) * c(q2) * c(q4) * s(q5) + s(q1) * c(q5) * s(q2) + c(q1) * s(q4) * s(q5)
    r33 = -s(q2) * c(q4) * s(q5) + c(q2) * c(q5)
    dx = c(q1) * s(q2) * d3 - s(q1) * d2 + d6 * r13
    dy = s(q1) * s(q2) * d3 + c(q1) * d2 + d6 * r23
    dz = c(q2) * d3 + d6 * r33
    T = r.forward_kinematics()
    diff = T[0:3, 2:4] - sp.Matrix([[r13, dx], [r23, dy], [r33, dz]])
    assert is_zero_matrix(diff)


def test_puma560_home_and_ready_poses(robots):
    r = robots["puma560"]
    # q = 0 by hand from the DH table: x = a2 + a3, y = -d3 (z1 = -y0), z = d4, R = I
    T0 = np.array(r.function("fk")(np.zeros(6)))
    np.testing.assert_allclose(T0, [[1, 0, 0, 0.4318 + 0.0203], [0, 1, 0, -0.15005],
                                    [0, 0, 1, 0.4318], [0, 0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(T0[:3, 3], [0.4521, -0.15005, 0.4318], atol=1e-12)
    # Corke's qr (arm up): the upper arm turns to +z, the rest keeps its home orientation
    Tr = np.array(r.function("fk")([0, math.pi / 2, -math.pi / 2, 0, 0, 0]))
    np.testing.assert_allclose(Tr, [[1, 0, 0, 0.0203], [0, 1, 0, -0.15005],
                                    [0, 0, 1, 0.4318 + 0.4318], [0, 0, 0, 1]], atol=1e-12)


def test_puma560_dynamic_parameters_are_corkes():
    r = symkin.load("puma560")
    # Corke / Armstrong: link masses, motor inertia Jm, gear ratio G, motor-side B and Tc
    mass = [0, 17.4, 4.8, 0.82, 0.34, 0.09]
    Jm = [200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6]
    G = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]
    B = [1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6]
    Tc = [(0.395, -0.435), (0.126, -0.071), (0.132, -0.105), (11.2e-3, -16.9e-3),
          (9.26e-3, -14.5e-3), (3.96e-3, -10.5e-3)]
    qlim_deg = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]
    for i, j in enumerate(r.joints):
        assert float(j.link.mass) == pytest.approx(mass[i], abs=0)
        assert float(j.motor_inertia) == pytest.approx(Jm[i], rel=1e-15)
        assert float(j.gear_ratio) == pytest.approx(G[i], rel=1e-15)
        # joint-side friction: viscous = G^2 B, Coulomb |G| Tc+ for qd > 0 and |G| |Tc-| for qd < 0
        assert float(j.viscous) == pytest.approx(G[i] ** 2 * B[i], rel=1e-12)
        assert float(j.coulomb) == pytest.approx(abs(G[i]) * Tc[i][0], rel=1e-12)
        assert float(j.coulomb_negative) == pytest.approx(abs(G[i]) * abs(Tc[i][1]), rel=1e-12)
        assert (j.lower, j.upper) == pytest.approx(tuple(math.radians(v) for v in qlim_deg[i]), rel=1e-15)


# ----------------------------------------------------------------------------
# panda == its URDF (to panda_link8)


PANDA = ("panda_description/urdf/panda.urdf", "panda_link8")


def test_panda_frames_equal_the_urdf_link_frames(robots):
    pin, model, data = _pinocchio(*PANDA)
    r = robots["panda"]
    assert model.nq == r.n == 7
    fids = [model.getFrameId(f"panda_link{i}") for i in range(1, 9)]
    rng = np.random.default_rng(RNG_SEED)
    worst = 0.0
    for _ in range(20):
        q = _random_q(r, rng)
        pin.framesForwardKinematics(model, data, q)
        for T, fid in zip(_frames(r, q), fids):   # link frames 1..7, then the tool = link8
            worst = max(worst, np.abs(T - data.oMf[fid].homogeneous).max())
    assert worst < 1e-12


def test_panda_inertials_equal_the_urdf(robots):
    _, model, _ = _pinocchio(*PANDA)
    r = robots["panda"]
    for i, j in enumerate(r.joints):
        Y = model.inertias[i + 1]     # link i+1, with the massless panda_link8 merged into link 7
        assert float(j.link.mass) == pytest.approx(Y.mass, abs=1e-12)
        np.testing.assert_allclose(np.array(j.link.com, dtype=float).ravel(), Y.lever, atol=1e-12)
        np.testing.assert_allclose(np.array(j.link.inertia, dtype=float), Y.inertia, atol=1e-12)


def test_panda_limits_and_friction_equal_the_urdf(robots):
    root = ET.fromstring(urdf(PANDA[0]).read_text())
    joints = {j.get("name"): j for j in root.findall("joint")}
    r = robots["panda"]
    for i, j in enumerate(r.joints):
        u = joints[f"panda_joint{i + 1}"]
        lim, dyn = u.find("limit"), u.find("dynamics")
        assert (j.lower, j.upper) == (float(lim.get("lower")), float(lim.get("upper")))
        assert (j.velocity_limit, j.effort_limit) == (float(lim.get("velocity")), float(lim.get("effort")))
        assert (float(j.viscous), float(j.coulomb)) == (float(dyn.get("damping")), float(dyn.get("friction")))


@pytest.mark.parametrize("name, tol", [
    ("panda", 1e-10),
    # ur5: 1e-9, the URDF's truncated pi/2 (5e-12 rad) times lever arms ~1 m and masses ~10 kg;
    # gravity is along -z in both (its base transform B is a rotation about z)
    ("ur5", 1e-9),
])
def test_dynamics_equal_pinocchio(robots, name, tol):
    """The spec's inertials (copied or generated from the URDF) reproduce the URDF's M and g."""
    pin, model, data = _pinocchio(*{"panda": PANDA, "ur5": UR5}[name])
    r = robots[name]
    M, g = _dynamics(r, "M"), _dynamics(r, "g")
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        q = _random_q(r, rng)
        Mp = pin.crba(model, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        np.testing.assert_allclose(np.array(M(q)), Mp, atol=tol)
        np.testing.assert_allclose(np.array(g(q)).ravel(), pin.computeGeneralizedGravity(model, data, q), atol=tol)


# ----------------------------------------------------------------------------
# panda_hand == the URDF's whole Panda to the TCP, fingers locked at 0


def test_panda_hand_equals_the_reduced_full_urdf_model(robots):
    """M, g and the TCP pose against Pinocchio's buildReducedModel of the full panda.urdf (fingers
    locked at 0); the bare ``panda`` differs by the hand's 0.76 kg."""
    import robot_data
    pin = pytest.importorskip("pinocchio")
    model = robot_data.reduced_pinocchio_model(urdf(PANDA[0]).read_text(), None, ["panda_hand_tcp"])
    data = model.createData()
    r, bare = robots["panda_hand"], robots["panda"]
    assert r.tool != bare.tool and float(r.joints[-1].link.mass) == pytest.approx(0.735522 + 0.76, abs=1e-12)
    fid = model.getFrameId("panda_hand_tcp")
    M, g, fk = r.function("M"), r.function("g"), r.function("fk")
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        q = _random_q(r, rng)
        Mp = pin.crba(model, data, q)
        np.testing.assert_allclose(np.array(M(q)), np.triu(Mp) + np.triu(Mp, 1).T, rtol=0, atol=1e-10)
        np.testing.assert_allclose(np.array(g(q)).ravel(), pin.computeGeneralizedGravity(model, data, q),
                                   rtol=0, atol=1e-10)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(np.array(fk(q)), data.oMf[fid].homogeneous, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------
# ur5 == its URDF up to constant base and tool transforms


UR5 = ("ur_description/urdf/ur5_robot.urdf", "tool0")
B_UR5 = _rz(math.pi)        # T_baselink_dh0: the URDF's `base` link
E_UR5 = np.eye(4)           # T_dh6_tool0


def test_ur5_tool_pose_is_B_T_dh_E(robots):
    pin, model, data = _pinocchio(*UR5)
    r = robots["ur5"]
    fid = model.getFrameId("tool0")
    # the URDF says the same about B: its `base` link is base_link rotated by -pi about z
    full = pin.buildModelFromUrdf(str(urdf(UR5[0])))
    fdata = full.createData()
    pin.framesForwardKinematics(full, fdata, np.zeros(6))
    np.testing.assert_allclose(fdata.oMf[full.getFrameId("base")].homogeneous, B_UR5, atol=1e-10)
    rng = np.random.default_rng(RNG_SEED)
    worst = 0.0
    for _ in range(20):
        q = _random_q(r, rng)
        pin.framesForwardKinematics(model, data, q)
        T_dh = _frames(r, q)[-1]
        worst = max(worst, np.abs(data.oMf[fid].homogeneous - B_UR5 @ T_dh @ E_UR5).max())
    assert worst < 1e-9


def test_ur5_link_frames_differ_from_the_urdf_by_constants(robots):
    pin, model, data = _pinocchio(*UR5)
    r = robots["ur5"]
    rng = np.random.default_rng(RNG_SEED)
    offsets = []
    for _ in range(5):
        q = _random_q(r, rng)
        pin.forwardKinematics(model, data, q)
        F = _frames(r, q)
        offsets.append([np.linalg.inv(data.oMi[i + 1].homogeneous) @ B_UR5 @ F[i] for i in range(6)])
    for i in range(6):
        for C in offsets[1:]:
            np.testing.assert_allclose(C[i], offsets[0][i], atol=1e-9)




def test_ur5_limits_equal_the_urdf(robots):
    root = ET.fromstring(urdf(UR5[0]).read_text())
    joints = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    r = robots["ur5"]
    assert len(joints) == r.n
    for j, u in zip(r.joints, joints):
        lim = u.find("limit")
        assert (j.lower, j.upper) == pytest.approx((float(lim.get("lower")), float(lim.get("upper"))), abs=1e-10)
        assert (j.velocity_limit, j.effort_limit) == (float(lim.get("velocity")), float(lim.get("effort")))


# ----------------------------------------------------------------------------
# puma560 dynamics == the same DH model built in Pinocchio


def _pinocchio_from_standard_dh(robot):
    """A Pinocchio model of a standard-DH robot, built here from the spec's table.

    In standard DH joint i moves about / along z_{i-1}: Pinocchio's joint i frame is DH frame
    i-1 moved by q_i (RZ or PZ), and link i's frame sits at the constant
    Tz(d) Rz(theta) Tx(a) Rx(alpha) from it. The motor's reflected inertia G^2 Jm is
    Pinocchio's armature; gravity is the spec's. Returns also the last link's X.
    """
    pin = pytest.importorskip("pinocchio")
    vals = robot.parameter_values
    num = lambda e: float(sp.sympify(e).subs(vals))  # noqa: E731
    model = pin.Model()
    model.gravity.linear = np.array([num(x) for x in robot.gravity])
    parent, placement = 0, pin.SE3.Identity()
    armature = []
    for j in robot.joints:
        a, alpha, d, theta = (num(j.table[k]) for k in ("a", "alpha", "d", "theta"))
        jm = pin.JointModelRZ() if j.type.value == "revolute" else pin.JointModelPZ()
        jid = model.addJoint(parent, jm, placement, j.name)
        X = (pin.SE3(pin.utils.rotate("z", theta), np.array([0, 0, d])) * pin.SE3(np.eye(3), np.array([a, 0, 0]))
             * pin.SE3(pin.utils.rotate("x", alpha), np.zeros(3)))
        link = j.link
        Y = pin.Inertia(num(link.mass), np.array([num(c) for c in link.com]),
                        np.array([[num(link.inertia[r, c]) for c in range(3)] for r in range(3)]))
        model.appendBodyToJoint(jid, Y, X)
        armature.append(num(j.gear_ratio) ** 2 * num(j.motor_inertia))
        parent, placement = jid, X
    model.armature = np.array(armature)
    return pin, model, model.createData(), placement.homogeneous


DH_ROBOTS = sorted(name for name, (conv, _) in EXPECTED.items() if conv == "dh")


@pytest.mark.parametrize("name", DH_ROBOTS)
def test_dh_dynamics_equal_pinocchio_built_from_the_table(robots, name):
    """The spec's inertials, motors and gravity mean what the DH convention says (Corke's
    link-frame COM and inertia for the Puma, Spong's for the others)."""
    r = robots[name]
    pin, model, data, X_last = _pinocchio_from_standard_dh(r)
    M, g = _dynamics(r, "M"), _dynamics(r, "g")
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(5):
        q = _random_q(r, rng)
        pin.framesForwardKinematics(model, data, q)
        # the table also gives the same last link frame as symkin's FK (tools are identity here)
        np.testing.assert_allclose(data.oMi[r.n].homogeneous @ X_last,
                                   _frames(r, q)[r.n - 1], atol=1e-12)
        Mp = pin.crba(model, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        # both sides compute in doubles from the same constants: 1e-10 absolute on entries <= ~5 kg m^2
        np.testing.assert_allclose(np.array(M(q)), Mp, atol=1e-10)
        np.testing.assert_allclose(np.array(g(q)).ravel(), pin.computeGeneralizedGravity(model, data, q), atol=1e-10)


def test_puma560_reflected_motor_inertia(robots):
    M = _dynamics(robots["puma560"], "M")
    # G^2 Jm dominates the Puma's wrist: 0.194 kg m^2 on joint 6 against the link's 4e-5
    assert np.array(M(np.zeros(6)))[5, 5] == pytest.approx(76.686 ** 2 * 33e-6 + 0.04e-3, rel=1e-12)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_symkin_eval_works_out_of_the_box(name):
    n = EXPECTED[name][1]
    q = ",".join(["0.1"] * n)
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["eval", name, "fk", "--q", q, "--json"]) == 0
    value = json.loads(out.getvalue())["value"]
    assert np.array(value).shape == (4, 4)


def test_puma560_reproduces_corkes_published_numbers(robots):
    """Reference values of Corke's Puma 560 at qn = [0, pi/4, pi, 0, pi/4, 0], printed to 4 decimals
    in robotics-toolbox-python's unit tests (tests/test_SerialLink.py: gravload, inertia,
    coriolis, itorque, accel). Tolerance 1.5e-4 = numpy's decimal=4 that those tests use."""
    r = robots["puma560"]
    qn = np.array([0, math.pi / 4, math.pi, 0, math.pi / 4, 0])
    M, C, g = (_dynamics(r, k) for k in ("M", "C", "g"))
    tol = dict(atol=1.5e-4, rtol=0)
    np.testing.assert_allclose(np.array(g(qn)).ravel(), [0, 31.6399, 6.0351, 0, 0.0283, 0], **tol)
    Mq = np.array(M(qn))
    np.testing.assert_allclose(Mq, [
        [3.6594, -0.4044, 0.1006, -0.0025, 0.0000, -0.0000],
        [-0.4044, 4.4137, 0.3509, 0.0000, 0.0024, 0.0000],
        [0.1006, 0.3509, 0.9378, 0.0000, 0.0015, 0.0000],
        [-0.0025, 0.0000, 0.0000, 0.1925, 0.0000, 0.0000],
        [0.0000, 0.0024, 0.0015, 0.0000, 0.1713, 0.0000],
        [-0.0000, 0.0000, 0.0000, 0.0000, 0.0000, 0.1941]], **tol)
    np.testing.assert_allclose(Mq @ [1, 2, 3, 1, 2, 3], [3.1500, 9.4805, 3.6189, 0.1901, 0.3519, 0.5823], **tol)
    np.testing.assert_allclose(np.array(C(qn, [1, 2, 3, 1, 2, 3])), [
        [-0.1735, -2.0494, -0.1178, -0.0002, -0.0045, 0.0001],
        [0.6274, 1.1572, 1.9287, -0.0015, -0.0003, -0.0000],
        [-0.3608, -0.7734, -0.0018, -0.0009, -0.0064, -0.0000],
        [0.0011, 0.0005, -0.0001, 0.0002, 0.0002, -0.0001],
        [-0.0002, 0.0028, 0.0046, -0.0002, -0.0000, -0.0000],
        [0.0001, 0.0000, 0.0000, 0.0000, 0.0000, 0]], **tol)
    # accel includes Corke's friction, whose Coulomb part is asymmetric (Tc+ != |Tc-|): rebuild it
    # here from his motor-side numbers; the spec's viscous part is exactly his G^2 B.
    G = np.array([-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686])
    B = np.array([1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6])
    Tc_pos = np.array([0.395, 0.126, 0.132, 11.2e-3, 9.26e-3, 3.96e-3])
    qd = np.array([0.1, 0.2, 0.8, 0.2, 0.5, 1.0])
    tau = np.array([1.0, 3.2, 1.8, 0.1, 0.7, 4.6])
    viscous = np.array([float(j.viscous) for j in r.joints])
    np.testing.assert_allclose(viscous, G ** 2 * B, rtol=1e-12)
    friction = viscous * qd + np.abs(G) * Tc_pos          # every qd > 0 here
    qdd = np.linalg.solve(Mq, tau - np.array(C(qn, qd)) @ qd - np.array(g(qn)).ravel() - friction)
    np.testing.assert_allclose(qdd, [-7.4102, -9.8432, -10.9694, -4.4314, -0.9881, 21.0228], **tol)


def test_puma560_friction_is_corkes_asymmetric_coulomb():
    """Corke's Puma 560 friction, from his published motor-side B, Tc = [Tc+, Tc-] and gear ratios G:
    tau_f = G^2 B qd + |G| Tc+ (qd > 0) or |G| Tc- (qd < 0) (the Robotics Toolbox's friction() is its
    negative); asymmetric, so joint 1 at +-1 rad/s differs by |G| (0.435 - 0.395) = 2.50 N m."""
    G = np.array([-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686])
    B = np.array([1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6])
    Tc = np.array([[0.395, -0.435], [0.126, -0.071], [0.132, -0.105], [11.2e-3, -16.9e-3],
                   [9.26e-3, -14.5e-3], [3.96e-3, -10.5e-3]])
    r = symkin.load("puma560")
    rng = np.random.default_rng(3)
    for qd in [np.ones(6), -np.ones(6), rng.uniform(-2, 2, 6)]:
        expected = G ** 2 * B * qd + np.abs(G) * np.where(qd > 0, Tc[:, 0], Tc[:, 1])
        assert np.allclose(r.evaluate("friction", np.zeros(6), qd=qd), expected, rtol=1e-12, atol=1e-12)
    up, down = (r.evaluate("friction", np.zeros(6), qd=s * np.ones(6))[0] for s in (1, -1))
    assert up + down == pytest.approx(-62.6111 * (0.435 - 0.395), rel=1e-12)
