"""``symkin derive --steps`` (issue 28): the forward kinematics as running products T_0^i = T_0^(i−1) A_i,
the Jacobian column by column (z_(i−1) × (o_n − o_(i−1)); z_(i−1), or z_(i−1); 0 for a prismatic
joint) and the statics τ = Jᵀ F, each step from the one before; checked against the numeric
forward kinematics and Jacobian, and against Spong's closed forms for the planar elbow."""
from __future__ import annotations

import json

import numpy as np
import pytest
import sympy as sp

import symkin
from helpers import run
from symkin.report.derivation import Options, derive
from symkin.report.kinematic_steps import FORCE, kinematic_steps


def _zero(e):
    """``e`` is 0 once its sums of angles are expanded (cheap, exact)."""
    return sp.expand(sp.expand_trig(e)) == 0


def test_planar2r_matches_spong(capsys):
    """Spong, Hutchinson & Vidyasagar (the two-link planar elbow of ch. 3 and 4): T_0^2 of the planar elbow, its Jacobian columns
    and τ = Jᵀ F in closed form, quoted here; and the printed worked solution shows them."""
    r = symkin.load("planar2r")
    q1, q2 = r.q
    a1, a2 = [next(s for s in r.parameters if str(s) == n) for n in ("a1", "a2")]
    s = kinematic_steps(r)
    c1, s1, c12, s12 = sp.cos(q1), sp.sin(q1), sp.cos(q1 + q2), sp.sin(q1 + q2)
    spong_T = sp.Matrix([[c12, -s12, 0, a1 * c1 + a2 * c12], [s12, c12, 0, a1 * s1 + a2 * s12],
                         [0, 0, 1, 0], [0, 0, 0, 1]])
    assert all(_zero(x) for x in s.pose - spong_T)
    spong_J = sp.Matrix([[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12],
                         [0, 0], [0, 0], [0, 0], [1, 1]])
    assert all(_zero(x) for x in sp.Matrix.hstack(*s.columns) - spong_J)
    fx, fy, nz = FORCE[0], FORCE[1], FORCE[5]
    spong_tau = [(-a1 * s1 - a2 * s12) * fx + (a1 * c1 + a2 * c12) * fy + nz, -a2 * s12 * fx + a2 * c12 * fy + nz]
    assert all(_zero(t - e) for t, e in zip(s.torque(), spong_tau))
    rc, out, _ = run(capsys, "derive", "planar2r", "--section", "fk_steps,jacobian_steps,statics", "--quiet")
    assert rc == 0
    assert "T_0^2 = T_0^1 A_2 = " in out and "a_1 c_1 + a_2 c_12" in out
    assert "J_1 = [z_0 × (o_2 − o_0); z_0] = " in out and "J_2 = [z_1 × (o_2 − o_1); z_1] = " in out
    assert "τ = Jᵀ F = " in out and "det J = a_1 a_2 s_2" in out
    # the printed τ = Jᵀ F (JSON) is Spong's
    tau = json.loads(derive(r, ["statics"], Options()).json())["quantities"]["steps_statics"]
    names = {str(x): x for x in list(r.parameters) + list(r.q) + list(FORCE)}
    assert all(_zero(sp.sympify(t, locals=names) - e) for t, e in zip(tau, spong_tau))


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda"])
def test_last_step_is_the_numeric_pose_and_jacobian(name):
    """DH with a tool (Puma), a prismatic joint (Stanford), modified DH (Panda): T_0^n and the
    columns equal symkin's numeric forward kinematics and base-frame Jacobian at seeded states."""
    r = symkin.load(name)
    s = kinematic_steps(r, numeric=True)
    fk, jac = r.numeric("fk"), r.numeric("jacobian", frame="base")
    T = sp.lambdify(list(r.q), s.pose, "numpy")
    J = sp.lambdify(list(r.q), sp.Matrix.hstack(*s.columns), "numpy")
    rng = np.random.default_rng(28)
    for _ in range(3):
        q = rng.uniform(-2.0, 2.0, r.n)
        assert np.allclose(np.array(T(*q), dtype=float), np.asarray(fk(q), dtype=float), atol=1e-12)
        assert np.allclose(np.array(J(*q), dtype=float), np.asarray(jac(q), dtype=float), atol=1e-12)


# ----------------------------------------------------------------------------- URDF, POE, trees
# Lynch & Park, Modern Robotics (2017), Example 4.5: the UR5 by its space-frame screws and home pose
LYNCH_UR5 = """
name: lynch_ur5
convention: poe
parameters: {W1: 0.109, W2: 0.082, L1: 0.425, L2: 0.392, H1: 0.089, H2: 0.095}
home: {matrix: [[-1, 0, 0, L1 + L2], [0, 0, 1, W1 + W2], [0, 1, 0, H1 - H2], [0, 0, 0, 1]]}
joints:
  - {name: t1, axis: [0, 0, 1], point: [0, 0, 0]}
  - {name: t2, axis: [0, 1, 0], point: [0, 0, H1]}
  - {name: t3, axis: [0, 1, 0], point: [L1, 0, H1]}
  - {name: t4, axis: [0, 1, 0], point: [L1 + L2, 0, H1]}
  - {name: t5, axis: [0, 0, -1], point: [L1 + L2, W1, 0]}
  - {name: t6, axis: [0, 1, 0], point: [L1 + L2, 0, H1 - H2]}
"""
# a revolute joint off the origin, a screw (pitch 0.05) and a prismatic joint on skew axes
POE_RSP = """
name: rsp
convention: poe
home: {xyz: [0.4, 0.1, 0.3], rpy: [0.2, -0.1, 0.5]}
joints:
  - {name: a, axis: [0, 0, 1], point: [0.1, 0.2, 0]}
  - {name: b, type: screw, axis: [0.6, 0, 0.8], point: [0.3, 0, 0.2], pitch: 0.05}
  - {name: c, type: prismatic, axis: [0, 0.6, -0.8]}
"""


def _tree_urdf(path):
    """A torso joint and two arms (one of them with a prismatic forearm): two leaves, two tips."""
    def joint(name, parent, child, xyz, rpy, axis, kind="revolute"):
        return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
                f'<limit lower="-2" upper="2" effort="10" velocity="1"/></joint>')
    links = "".join(f'<link name="{n}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
                    f'ixy="0" ixz="0" iyz="0"/></inertial></link>' for n in
                    ("base", "torso", "l1", "l2", "r1", "r2"))
    path.write_text(f'<robot name="ytree">{links}'
                    + joint("waist", "base", "torso", "0 0 0.3", "0 0 0", "0 0 1")
                    + joint("l_shoulder", "torso", "l1", "0 0.2 0.1", "0.3 0 0", "0 1 0")
                    + joint("l_elbow", "l1", "l2", "0.25 0 0", "0 0.2 0", "0 0 1")
                    + joint("r_shoulder", "torso", "r1", "0 -0.2 0.1", "-0.3 0 0", "1 0 0")
                    + joint("r_slide", "r1", "r2", "0.2 0 0", "0 0 0.4", "1 0 0", "prismatic")
                    + "</robot>")
    return path


def _at(M, q, x):
    """``M`` at ``q = x``, as floats (SymPy folds each sin, cos and product of numbers at once)."""
    return np.array(sp.Matrix(M).xreplace(dict(zip(q, (sp.Float(v) for v in x)))), dtype=float)


def _steps_agree(r, pose_of, seed, links=True):
    """The steps against an independent reference ``pose_of(frame, q)`` (4x4 NumPy): every running
    product T_0^i is the pose of joint i's link (``links``), every tip's product its pose, and its
    columns the base-frame Jacobian [v; ω] of central differences of that pose (h = 1e-6; 1e-7)."""
    s = kinematic_steps(r, numeric=True)
    q = list(r.q)
    rng = np.random.default_rng(seed)
    states = [rng.uniform(-1.5, 1.5, r.n) for _ in range(2)]
    if links:
        for i, j in enumerate(r.joints):
            link = j.link_name or f"link{i + 1}"          # a spec's links are link1, link2, ...
            for x in states:
                assert np.allclose(_at(s.T[i + 1], q, x), pose_of(link, x), atol=1e-12), link
    h = 1e-6
    for t in s.tips:
        for x in states:
            P = pose_of(t.name, x)
            assert np.allclose(_at(t.pose, q, x), P, atol=1e-12), t.name
            fd = np.zeros((6, r.n))
            for k in range(r.n):
                e = np.eye(r.n)[k] * h
                dP = (pose_of(t.name, x + e) - pose_of(t.name, x - e)) / (2 * h)
                W = dP[:3, :3] @ P[:3, :3].T
                fd[:, k] = np.r_[dP[:3, 3], W[2, 1], W[0, 2], W[1, 0]]
            assert np.allclose(_at(sp.Matrix.hstack(*t.columns), q, x), fd, atol=1e-7), t.name
    return s


def _pinocchio_poses(path, r):
    """``pose_of(link, q)`` by Pinocchio's frame placements of the URDF (joints matched by name)."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()

    def pose_of(link, q):
        qp = pin.neutral(model)
        for i, j in enumerate(r.joints):
            qp[model.joints[model.getJointId(j.name)].idx_q] = q[i]
        pin.framesForwardKinematics(model, data, qp)
        return data.oMf[model.getFrameId(link)].homogeneous
    return pose_of


def _exp6(S, t):
    """e^([S] t) by Lynch & Park's Proposition 3.25: R = I + sin t [ω] + (1 − cos t) [ω]², p = (I t +
    (1 − cos t) [ω] + (t − sin t) [ω]²) v; a prismatic screw (ω = 0) translates by v t."""
    v, w = S[:3], S[3:]
    W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(t) * W + (1 - np.cos(t)) * W @ W
    T[:3, 3] = (np.eye(3) * t + (1 - np.cos(t)) * W + (t - np.sin(t)) * W @ W) @ v
    return T


def _poe_poses(joints, home, n):
    """``pose_of`` of Lynch & Park's product: S_i = [−ω × q + h ω; ω] (prismatic [v; 0]),
    T_0^i = e^[S_1]q_1 ⋯ e^[S_i]q_i, the tool e^[S_1]q_1 ⋯ e^[S_n]q_n M."""
    S = []
    for w, p, h, prismatic in joints:
        w, p = np.array(w, float) / np.linalg.norm(w), np.array(p, float)
        S.append(np.r_[w, 0, 0, 0] if prismatic else np.r_[-np.cross(w, p) + h * w, w])

    def pose_of(frame, q):
        T = np.eye(4)
        upto = n if frame is None else frame
        for k in range(upto):
            T = T @ _exp6(S[k], q[k])
        return T @ home if frame is None else T
    return pose_of


def test_urdf_steps_ur5_against_pinocchio(capsys):
    """example-robot-data's UR5: every T_0^i is Pinocchio's placement of that link, both tool frames'
    (ee_link, tool0) poses too, and the columns their Jacobian."""
    from robot_data import urdf
    path = urdf("ur_description/urdf/ur5_robot.urdf")
    r = symkin.load(str(path))
    s = _steps_agree(r, _pinocchio_poses(path, r), 5)
    # A_i = O_i e^([xi_i] q_i): the origin of the URDF's first joint (0, 0, 0.089159), a turn about z
    assert s.origin_factor[0] == sp.Matrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, sp.Float(0.089159)], [0, 0, 0, 1]])
    assert all(_zero(x) for x in s.motion[0][:3, :3] - sp.rot_axis3(-r.q[0]))
    rc, out, _ = run(capsys, "derive", str(path), "--section", "fk_steps,jacobian_steps", "--quiet")
    assert rc == 0
    assert "A_i = O_i e^([ξ_i] q_i)" in out and "T_0^2 = T_0^1 A_2 = " in out
    assert "O_1 = " in out and "e^([ξ_1] q_1) = " in out
    assert "The tool frame tool0, at o_tool0" in out and "J_tool0,2 = [z_2 × (o_tool0 − o_2); z_2] = " in out


def test_poe_steps_lynch_ur5():
    """Lynch & Park's Example 4.5: at θ_2 = −π/2, θ_5 = π/2 (others 0) the product of exponentials
    gives T = [[0, −1, 0, 0.095], [1, 0, 0, 0.109], [0, 0, 1, 0.988], [0, 0, 0, 1]] (quoted)."""
    from symkin.io.spec import load_spec_text
    r = load_spec_text(LYNCH_UR5)
    W1, W2, L1, L2, H1, H2 = 0.109, 0.082, 0.425, 0.392, 0.089, 0.095
    home = np.array([[-1, 0, 0, L1 + L2], [0, 0, 1, W1 + W2], [0, 1, 0, H1 - H2], [0, 0, 0, 1]])
    axes = [([0, 0, 1], [0, 0, 0]), ([0, 1, 0], [0, 0, H1]), ([0, 1, 0], [L1, 0, H1]),
            ([0, 1, 0], [L1 + L2, 0, H1]), ([0, 0, -1], [L1 + L2, W1, 0]), ([0, 1, 0], [L1 + L2, 0, H1 - H2])]
    poses = _poe_poses([(w, p, 0, False) for w, p in axes], home, 6)
    s = _steps_agree(r, lambda f, q: poses(None if f == r.tips[0] else int(f[-1]), q), 45, links=False)
    for i in range(1, 7):
        x = np.linspace(-1, 1, 6) * i
        assert np.allclose(_at(s.T[i], r.q, x), poses(i, x), atol=1e-12)
    T = _at(s.pose, r.q, [0, -np.pi / 2, 0, 0, np.pi / 2, 0])
    assert np.allclose(T, [[0, -1, 0, 0.095], [1, 0, 0, 0.109], [0, 0, 1, 0.988], [0, 0, 0, 1]], atol=1e-12)
    # o_2: the axis' foot (0, 0, H1) stays where it is under e^[S_1]t_1
    assert kinematic_steps(r).origin[1] == sp.Matrix([0, 0, r.symbol("H1")])
    text = derive(r, ["fk_steps", "jacobian_steps"], Options()).render("text")
    assert "T_0^2 = T_0^1 e^([S_2] t_2) = " in text and "T_0^5 e^([S_6] t_6) M" in text
    assert "J_2 = [z_2 × (o_6 − o_2); z_2] = " in text


def test_poe_steps_screw_and_prismatic():
    from symkin.io.spec import load_spec_text
    r = load_spec_text(POE_RSP)
    def rot(axis, t):
        c, s_ = np.cos(t), np.sin(t)
        return {"x": np.array([[1, 0, 0], [0, c, -s_], [0, s_, c]]), "y": np.array([[c, 0, s_], [0, 1, 0], [-s_, 0, c]]),
                "z": np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])}[axis]
    R = rot("z", 0.5) @ rot("y", -0.1) @ rot("x", 0.2)              # URDF rpy: Rz(yaw) Ry(pitch) Rx(roll)
    home = np.eye(4)
    home[:3, :3], home[:3, 3] = np.array(R, dtype=float), [0.4, 0.1, 0.3]
    poses = _poe_poses([([0, 0, 1], [0.1, 0.2, 0], 0, False), ([0.6, 0, 0.8], [0.3, 0, 0.2], 0.05, False),
                        ([0, 0.6, -0.8], [0, 0, 0], 0, True)], home, 3)
    s = _steps_agree(r, lambda f, q: poses(None, q), 7, links=False)
    assert s.pitch == [0, sp.Float(0.05), 0]
    text = derive(r, ["jacobian_steps"], Options()).render("text")
    assert "[z × (o_n − o) + h z; z]" in text and "J_2 = [z_2 × (o_3 − o_2) + h_2 z_2; z_2]" in text
    assert "J_3 = [z_3; 0]" in text and "h_2 = 0.05" in text


def test_tree_steps_a_branch_per_tip(tmp_path, capsys):
    """A torso and two arms (URDF, two leaves): each tip's pose and columns are Pinocchio's, the other
    arm's columns 0; the derivation prints a Jacobian and a τ = Jᵀ F per tool frame."""
    path = _tree_urdf(tmp_path / "ytree.urdf")
    r = symkin.load(str(path))
    assert sorted(r.tips) == ["l2", "r2"]
    s = _steps_agree(r, _pinocchio_poses(path, r), 3)
    by_name = {t.name: t for t in s.tips}
    assert by_name["l2"].branch == [0, 1, 2] and by_name["r2"].branch == [0, 3, 4]
    for t in s.tips:
        assert all(t.columns[k] == sp.zeros(6, 1) for k in range(r.n) if k not in t.branch)
    assert s.parent == [None, 0, 1, 2, 1, 4]
    rc, out, _ = run(capsys, "derive", str(path), "--section", "fk_steps,jacobian_steps,statics", "--quiet")
    assert rc == 0
    assert "T_0^4 = T_0^1 A_4 = " in out                         # the right shoulder hangs from the torso
    assert "The tool frame r2, at o_r2" in out and "J_r2,5 = [z_5; 0] = " in out
    assert "J_l2,3 = [z_3 × (o_l2 − o_3); z_3]" in out
    assert "τ_l2 = J_l2ᵀ F" in out and "τ_r2 = J_r2ᵀ F" in out


def _dh(a, alpha, d, theta):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def test_dh_tree_spec_names_the_parent_frame(tmp_path, capsys):
    """A DH tree: joint 3 hangs from link 1, so it turns about z_1 through o_1 (Spong's A_i, written out
    here, multiplied along the parents)."""
    spec = tmp_path / "dhtree.yaml"
    spec.write_text("name: dhtree\nconvention: dh\nparameters: {l1: 0.3, l2: 0.25}\njoints:\n"
                    "  - {name: q1, a: 0, alpha: pi/2, d: l1, theta: 0}\n"
                    "  - {name: q2, a: l2, alpha: 0, d: 0, theta: 0, parent: q1}\n"
                    "  - {name: q3, a: 0.1, alpha: 0, d: 0, theta: 0, parent: q1}\n")
    r = symkin.load(str(spec))

    def pose_of(frame, q):
        T1 = _dh(0, np.pi / 2, 0.3, q[0])
        return {"link1": T1, "link2": T1 @ _dh(0.25, 0, 0, q[1])}.get(frame, T1 @ _dh(0.1, 0, 0, q[2]))
    _steps_agree(r, pose_of, 1)
    rc, out, _ = run(capsys, "derive", str(spec), "--section", "fk_steps,jacobian_steps", "--quiet")
    assert rc == 0
    assert "T_0^3 = T_0^1 A_3 = " in out and "J_3 = [z_1 × (o_3 − o_1); z_1] = " in out
    assert "Joints 2 are not on the tool's branch" in out
