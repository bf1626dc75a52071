"""Forward kinematics and Jacobians against textbook closed forms and identities."""
import math

import numpy as np
import pytest
import sympy as sp

import robot_data
import symkin
from symkin import lie
from symkin.io.spec import load_spec_text


def zero(M):
    return sp.simplify(M) == sp.zeros(*M.shape)


@pytest.fixture(scope="module")
def r2():
    return symkin.load("planar2r")


def test_planar2r_T02_closed_form(r2):
    q1, q2 = r2.q
    a1, a2 = r2.symbol("a1"), r2.symbol("a2")
    c1, s1, c12, s12 = sp.cos(q1), sp.sin(q1), sp.cos(q1 + q2), sp.sin(q1 + q2)
    expected = sp.Matrix([[c12, -s12, 0, a1 * c1 + a2 * c12],
                          [s12, c12, 0, a1 * s1 + a2 * s12],
                          [0, 0, 1, 0], [0, 0, 0, 1]])
    assert zero(r2.forward_kinematics() - expected)


def test_planar2r_jacobian_and_determinant(r2):
    q1, q2 = r2.q
    a1, a2 = r2.symbol("a1"), r2.symbol("a2")
    s1, c1, s12, c12 = sp.sin(q1), sp.cos(q1), sp.sin(q1 + q2), sp.cos(q1 + q2)
    expected = sp.Matrix([[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12],
                          [0, 0], [0, 0], [0, 0], [1, 1]])
    assert zero(r2.jacobian() - expected)
    det = r2.jacobian_determinant()
    assert sp.simplify(det - a1 * a2 * sp.sin(q2)) == 0
    sing = r2.singular_configurations()
    values = sorted(float(v) for sols in sing.values() for s in sols for v in s.values())
    assert values == pytest.approx([0.0, math.pi])


def test_planar2r_manipulability(r2):
    q2 = r2.q[1]
    a1, a2 = r2.symbol("a1"), r2.symbol("a2")
    w = r2.manipulability()
    assert sp.simplify(w ** 2 - (a1 * a2 * sp.sin(q2)) ** 2) == 0


def test_planar3r_T03_has_c123():
    r = symkin.load("planar3r")
    T = sp.simplify(r.forward_kinematics())
    q1, q2, q3 = r.q
    assert sp.simplify(T[0, 0] - sp.cos(q1 + q2 + q3)) == 0
    assert sp.simplify(T[1, 0] - sp.sin(q1 + q2 + q3)) == 0
    a = [r.symbol(k) for k in ("a1", "a2", "a3")]
    x = a[0] * sp.cos(q1) + a[1] * sp.cos(q1 + q2) + a[2] * sp.cos(q1 + q2 + q3)
    assert sp.simplify(T[0, 3] - x) == 0


def test_statics_is_jacobian_transpose(r2):
    """A force f at the tip of a 2R arm: tau = J_v^T f (virtual work)."""
    F = sp.Matrix([sp.Symbol("fx"), sp.Symbol("fy"), 0, 0, 0, 0])
    tau = r2.joint_torques(F)
    assert zero(tau - r2.jacobian().T * F)


def rand_q(robot, rng):
    lo = np.maximum(robot.lower, -math.pi)
    hi = np.minimum(robot.upper, math.pi)
    return rng.uniform(lo, hi)


@pytest.mark.parametrize("name", ["planar2r", "planar3r", "scara", "stanford", "puma560", "ur5", "panda"])
def test_jacobians_match_finite_differences(name):
    """J_base qd = [p_dot; w] with p_dot and w = vee(R_dot R^T) by central differences (h = 1e-6,
    error O(h^2) ~ 1e-12 plus rounding 1e-16/h ~ 1e-10: tolerance 1e-7)."""
    robot = robot_data.load(name)                  # the session's robot (its fk is the IK tests' too)
    fk = robot.function("fk")
    Jf = {f: robot.function("jacobian", frame=f) for f in ("base", "space", "body")}
    rng = np.random.default_rng(7)
    for _ in range(3):
        q, qd = rand_q(robot, rng), rng.normal(size=robot.n)
        h = 1e-6
        Tp, Tm, T = (np.array(fk(x)) for x in (q + h * qd, q - h * qd, q))
        Td = (Tp - Tm) / (2 * h)
        v = Td[0:3, 3]
        w = lie.vee(Td[0:3, 0:3] @ T[0:3, 0:3].T).ravel()
        assert np.allclose(np.array(Jf["base"](q)) @ qd, np.r_[v, w], atol=1e-7)
        # space: [v_s; w] with [V_s] = T_dot T^-1 ; body: [V_b] = T^-1 T_dot
        Vs = lie.vee(Td @ lie.se3_inverse(T)).ravel()
        Vb = lie.vee(lie.se3_inverse(T) @ Td).ravel()
        assert np.allclose(np.array(Jf["space"](q)) @ qd, Vs, atol=1e-7)
        assert np.allclose(np.array(Jf["body"](q)) @ qd, Vb, atol=1e-7)


def test_jacobian_derivative_matches_finite_difference():
    robot = robot_data.load("puma560") if "puma560" in symkin.builtin_names() else robot_data.load("planar2r")
    J = robot.function("jacobian")
    Jd = robot.function("jacobian_dot")
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-1, 1, robot.n), rng.normal(size=robot.n)
    h = 1e-6
    fd = (np.array(J(q + h * qd)) - np.array(J(q - h * qd))) / (2 * h)
    assert np.allclose(np.array(Jd(q, qd)), fd, atol=1e-7)


SPEC_RPR = """
name: rpr
convention: dh
parameters: {l1: 0.5, l2: 0.3}
joints:
  - {name: t1, type: revolute, a: 0, alpha: pi/2, d: l1, theta: 0}
  - {name: d2, type: prismatic, a: 0, alpha: -pi/2, d: 0.2, theta: pi/2}
  - {name: t3, type: revolute, a: l2, alpha: 0, d: 0, theta: 0}
"""


def test_analytic_jacobian_rates():
    """J_a qd = d/dt [p; rpy] and [p; zyz] by finite differences."""
    robot = load_spec_text(SPEC_RPR)
    fk = robot.function("fk")
    rng = np.random.default_rng(4)
    q, qd = np.array([0.3, 0.4, 0.5]), rng.normal(size=3)
    h = 1e-6
    for conv, to_angles in (("rpy", lie.matrix_to_rpy), ("zyz", lie.matrix_to_zyz)):
        Ja = np.array(robot.function("analytic_jacobian", convention=conv)(q))

        def x(qq):
            T = np.array(fk(qq))
            return np.r_[T[0:3, 3], np.array(to_angles(T[0:3, 0:3]), dtype=float)]
        fd = (x(q + h * qd) - x(q - h * qd)) / (2 * h)
        assert np.allclose(Ja @ qd, fd, atol=1e-6), conv


def test_symbolic_and_casadi_fk_agree():
    robot = load_spec_text(SPEC_RPR)
    q = [0.1, 0.25, -0.7]
    Ts = robot.forward_kinematics(numeric=True).subs(dict(zip(robot.q, q)))
    assert np.allclose(np.array(Ts.evalf(), dtype=float), np.array(robot.function("fk")(q)), atol=1e-14)


def test_base_and_tool_transforms():
    text = SPEC_RPR + "base: {xyz: [1, 2, 3], rpy: [0, 0, pi/2]}\ntool: {xyz: [0, 0, 0.1]}\n"
    robot = load_spec_text(text)
    plain = load_spec_text(SPEC_RPR)
    q = [0.2, 0.1, 0.3]
    B = lie.xyz_rpy([1, 2, 3], [0, 0, math.pi / 2])
    E = lie.xyz_rpy([0, 0, 0.1], [0, 0, 0])
    assert np.allclose(np.array(robot.function("fk")(q)), B @ np.array(plain.function("fk")(q)) @ E)
    # --point: a point in tool coordinates expressed in the world
    p = robot.evaluate("fk", q, point=[0.0, 0.0, 0.0])
    assert np.allclose(p, (B @ np.array(plain.function("fk")(q)) @ E)[0:3, 3])


def test_symbolic_parameters_become_inputs():
    text = SPEC_RPR.replace("{l1: 0.5, l2: 0.3}", "{l1: 0.5, l2: null}")
    robot = load_spec_text(text)
    f = robot.function("fk")
    assert f.name_in() == ["q", "p"]
    T1 = np.array(f([0.1, 0.2, 0.3], [0.3]))
    T2 = np.array(load_spec_text(SPEC_RPR).function("fk")([0.1, 0.2, 0.3]))
    assert np.allclose(T1, T2)
    with pytest.raises(ValueError, match="l2"):
        robot.evaluate("fk", [0.1, 0.2, 0.3])
    assert np.allclose(robot.evaluate("fk", [0.1, 0.2, 0.3], params={"l2": 0.3}), T2)


def test_simplify_option_gives_textbook_forms(r2):
    q1, q2 = r2.q
    a1, a2 = r2.symbol("a1"), r2.symbol("a2")
    T = r2.forward_kinematics(simplify=True)
    assert T[0, 0] == sp.cos(q1 + q2)
    assert sp.expand(T[0, 3] - (a1 * sp.cos(q1) + a2 * sp.cos(q1 + q2))) == 0
    J = r2.jacobian(simplify=True)
    assert J[1, 1] == a2 * sp.cos(q1 + q2)
    # the raw form is kept as well (cached separately) and equal
    assert zero(r2.forward_kinematics() - T)


def test_forward_kinematics_simplify_is_the_textbook_form():
    """``simplify=True`` goes through derive's pipeline: planar2r and planar3r give Spong's closed
    forms exactly (structurally, no simplify in the check), and equal the raw pose."""
    for name in ("planar2r", "planar3r"):
        r = symkin.load(name)
        q = list(r.q)
        a = [r.symbol(f"a{i + 1}") for i in range(r.n)]
        angle = [sum(q[:k + 1]) for k in range(r.n)]
        T = r.forward_kinematics(simplify=True)
        assert T[0, 0] == sp.cos(angle[-1]) and T[1, 0] == sp.sin(angle[-1]) and T[0, 1] == -sp.sin(angle[-1])
        assert T[0, 3] == sp.Add(*[a[k] * sp.cos(angle[k]) for k in range(r.n)])
        assert T[1, 3] == sp.Add(*[a[k] * sp.sin(angle[k]) for k in range(r.n)])
        assert zero(r.forward_kinematics() - T)


def test_forward_kinematics_simplify_drops_urdf_round_off():
    """The UR5 URDF (example-robot-data): its origins' round-off (``2.08e-12*sin(...)``) is gone from
    the tidied pose, which still equals the raw pose at seeded states (1e-9, the dropped round-off)."""
    from robot_data import urdf
    r = symkin.load(str(urdf("ur_description/urdf/ur5_robot.urdf")), tip="tool0")
    T = r.forward_kinematics(simplify=True)
    floats = [abs(float(f)) for f in T.atoms(sp.Float)]
    assert floats and min(floats) > 1e-6
    raw = sp.lambdify(list(r.q), r.forward_kinematics(), "numpy")
    tidy = sp.lambdify(list(r.q), T, "numpy")
    rng = np.random.default_rng(28)
    for _ in range(3):
        q = rng.uniform(-3, 3, r.n)
        assert np.allclose(np.array(raw(*q), dtype=float), np.array(tidy(*q), dtype=float), atol=1e-9)


def test_frame_functions_built_from_shared_poses_equal_fresh_ones():
    """The SX poses of a chain are built once and shared by its frame functions: a Jacobian, J-dot or fk
    built after others (on shared poses) is, instruction for instruction, the one a fresh robot builds
    first (its serialisation is the same text)."""
    def fresh(quantity, **opts):
        return symkin.load("puma560").function(quantity, **opts).serialize()
    r = symkin.load("puma560")
    r.function("fk")
    r.function("jacobian", frame="base")
    for quantity, opts in [("jacobian", {"frame": "body"}), ("jacobian_dot", {"frame": "space"}),
                           ("frame_bias", {}), ("fk", {"link": "link3"}), ("jacobian", {"link": "link3"})]:
        assert r.function(quantity, **opts).serialize() == fresh(quantity, **opts), quantity
