"""``symkin derive`` of a floating-base robot: the base pose from the quaternion, the limbs relative to
the base, and ``M`` in its blocks. What it prints (the JSON quantities, evaluated at seeded random
states) is checked against symkin's numeric path of the floating robot (CasADi, spatial algorithms:
``fk``, ``jacobian`` with ``--frame base``, ``M``) and against Pinocchio's ``crba`` on solo12 with a
free flyer (one leg moving, the others locked at 0, to keep the test fast). Tolerance 1e-9 relative."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import symkin
from helpers import HOPPER, one_error, run
from robot_data import urdf
from symkin.report.floating_base import BASE_NAMES, derive_floating

SPEC = HOPPER
TOL = 1e-9


def relerr(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.fixture(scope="module")
def hopper(tmp_path_factory):
    path = tmp_path_factory.mktemp("floating_derive") / "hopper.yaml"
    path.write_text(SPEC)
    robot = symkin.load(str(path))
    return path, robot, derive_floating(robot, ["T", "J", "inertia", "M", "g"])


def _evaluator(fixed_q, robot, constants=()):
    """``f(expr, q)``: a printed expression at the floating robot's ``q`` (the document's named constants by
    their definitions, then base symbols, joint symbols, values)."""
    base = [sp.Symbol(n, real=True) for n in BASE_NAMES]
    symbols = base + list(fixed_q)
    values = robot.parameter_values
    named = {c: definition for c, definition, _ in constants}

    def f(expr, q):
        sub = {s: float(x) for s, x in zip(symbols, q)} | values
        return np.array(sp.Matrix(expr).xreplace(named).xreplace(sub).evalf(), dtype=float)
    return f


def skew(p):
    return np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])


def test_printed_quantities_match_numeric(hopper):
    _, robot, result = hopper
    data = result.document.data
    Q = data["quantities"]
    assert data["floating"] and (data["nq"], data["nv"]) == (9, 8)
    fixed_q = [s for s in sp.Matrix(Q["M"]).free_symbols | sp.Matrix(Q["T"]).free_symbols
               if s.name in ("q1", "q2")]
    fixed_q = sorted(fixed_q, key=lambda s: s.name)
    ev = _evaluator(fixed_q, robot, data.get("constants", []))
    M, fk, J = robot.numeric("M"), robot.numeric("fk"), robot.numeric("jacobian", frame="base")
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = robot.random_configuration(rng)
        assert relerr(ev(Q["M"], q), M(q)) < TOL
        Tw = ev(Q["T_world_base"], q) @ ev(Q["T"], q)          # T_world^f = T_world^base T_0^f
        assert relerr(Tw, fk(q)) < TOL
        R, p, Jl = ev(Q["R_base"], q), ev(Q["T"], q)[:3, 3], ev(Q["J"], q)
        inner = np.block([[np.eye(3), -skew(p), Jl[:3]], [np.zeros((3, 3)), np.eye(3), Jl[3:]]])
        assert relerr(np.kron(np.eye(2), R) @ inner, J(q)) < TOL
        Mq = ev(Q["M"], q)
        assert relerr(Mq[:3, :3], np.eye(3) * 3.7) < TOL     # the total mass in the top-left block


def test_printed_text(hopper):
    _, _, result = hopper
    text = result.text()
    for piece in ("q_w", "w last (Pinocchio's order", "in its own frame", "R(q_b) =", "T_world^base",
                  "M_bb", "M_bj", "M_jj", "T_world^f(q) = T_world^base(q_b) T_0^f", "LOCAL_WORLD_ALIGNED",
                  "The base body 'base' (moved by the free-flyer)"):
        assert piece in text, piece
    assert "C(q, v), g(q) and the equations of motion depend on the base orientation" in text


def test_solo12_printed_M_vs_pinocchio():
    pin = pytest.importorskip("pinocchio")
    path = str(urdf("solo_description/robots/solo12.urdf"))
    moving = ["FL_HAA", "FL_HFE", "FL_KFE"]
    model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    others = [n for n in model.names[2:] if n not in moving]
    robot = symkin.load(path, floating_base=True, tip="FL_FOOT", lock={n: 0.0 for n in others})
    assert robot.joint_names[1:] == moving
    model = pin.buildReducedModel(model, [model.getJointId(n) for n in others], pin.neutral(model))
    data = model.createData()
    result = derive_floating(robot, ["M"])
    Mp = result.document.data["quantities"]["M"]
    fixed_q = sorted((s for s in sp.Matrix(Mp).free_symbols if s.name in moving), key=lambda s: moving.index(s.name))
    ev = _evaluator(fixed_q, robot, result.document.data.get("constants", []))
    rng = np.random.default_rng(5)
    q = robot.random_configuration(rng)
    Mpin = pin.crba(model, data, q)                  # same q layout: [x, y, z, qx, qy, qz, qw, legs]
    Mpin = np.triu(Mpin) + np.triu(Mpin, 1).T
    assert relerr(ev(Mp, q), Mpin) < TOL


def test_cli(capsys, hopper, tmp_path):
    path, _, _ = hopper
    rc, out, _ = run(capsys, "derive", str(path), "--section", "table", "--quiet")
    assert rc == 0 and "Base pose" in out and "R(q_b) =" in out and "nq = 9, nv = 8" in out
    rc, _, err = run(capsys, "derive", str(path), "--section", "ik")
    assert rc == 2 and "not for a floating-base robot" in one_error(err)
    rc, _, err = run(capsys, "derive", str(path), "--element", "M_11")
    assert rc == 2 and "--element" in one_error(err)
    ball = tmp_path / "ball.yaml"
    ball.write_text(SPEC.replace("name: q2, type: revolute", "name: s2, type: spherical"))
    rc, _, err = run(capsys, "derive", str(ball))
    assert rc == 2 and "spherical joint 's2'" in one_error(err)


def test_mjcf_freejoint(capsys, tmp_path):
    """An MJCF <freejoint/> body with one hinge: printed, its free joint named after the body and not
    listed among locked joints; the world pose of the arm's frame through the printed base pose."""
    xml = tmp_path / "flyer.xml"
    xml.write_text("""<mujoco model="flyer"><worldbody>
      <body name="torso" pos="0 0 1"><freejoint/><geom type="box" size="0.1 0.1 0.1" mass="2"/>
        <body name="arm" pos="0.2 0 0"><joint name="hinge" type="hinge" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="0.5"/></body></body>
    </worldbody></mujoco>""")
    rc, out, _ = run(capsys, "derive", str(xml), "--fk", "--quiet")
    assert rc == 0 and "free-flyer 'torso_free' moves the base body 'torso'" in out
    assert "locked at their neutral" not in out
    robot = symkin.load(str(xml))
    data = derive_floating(robot, ["T"]).document.data
    Q = data["quantities"]
    q = robot.random_configuration(np.random.default_rng(1))
    ev = _evaluator([s for s in sp.Matrix(Q["T"]).free_symbols if s.name == "hinge"], robot, data.get("constants", []))
    assert relerr(ev(Q["T_world_base"], q) @ ev(Q["T"], q), robot.numeric("fk")(q)) < TOL


def test_mjcf_free_joint_damping_printed(tmp_path):
    """A free joint's ``damping`` (modelled: ``b v`` on the six base velocities) is printed with the limbs'
    friction: the printed base rows of tau_f equal the floating robot's friction at random velocities; its
    ``armature`` is on the diagonal of the printed ``M_bb`` (said in the text), as in the numeric ``M``."""
    xml = tmp_path / "damped.xml"
    xml.write_text("""<mujoco model="damped"><worldbody>
      <body name="torso" pos="0 0 1"><joint name="root" type="free" damping="0.7" armature="0.25"/>
        <geom type="box" size="0.1 0.1 0.1" mass="2"/>
        <body name="arm" pos="0.2 0 0"><joint name="hinge" type="hinge" axis="0 1 0" damping="0.3"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="0.5"/></body></body>
    </worldbody></mujoco>""")
    robot = symkin.load(str(xml))
    result = derive_floating(robot, ["M", "friction"])
    data = result.document.data["quantities"]
    assert "motor inertia 0.25 of the free-flyer 'root'" in result.text()
    hinge = [x for x in sp.Matrix(data["M"]).free_symbols if x.name == "hinge"]
    ev = _evaluator(hinge, robot, result.document.data.get("constants", []))
    q = robot.random_configuration(np.random.default_rng(2))
    assert relerr(ev(data["M"], q), robot.numeric("M")(q)) < TOL
    assert relerr(ev(data["M"], q)[:3, :3], np.eye(3) * (2.5 + 0.25)) < TOL     # the total mass, plus the armature
    tf = sp.Matrix(data["friction_base"])
    vb = sorted(tf.free_symbols, key=lambda s: "v_bx v_by v_bz ω_bx ω_by ω_bz".split().index(s.name))
    v = np.random.default_rng(3).uniform(-2, 2, robot.nv)
    printed = np.array(tf.subs(dict(zip(vb, v[:6]))), dtype=float).ravel()
    want = np.asarray(robot.numeric("friction")(v), dtype=float).ravel()
    assert len(vb) == 6 and relerr(printed, want[:6]) < TOL and relerr(want[:6], 0.7 * v[:6]) < TOL


def test_one_free_body_is_a_clear_error(capsys, tmp_path):
    """A rigid body on its free joint alone (MuJoCo's free box, a quadrotor): no limbs to print; one error
    line, not the internal error of the empty Jacobian's task rows."""
    xml = tmp_path / "box.xml"
    xml.write_text('<mujoco model="box"><worldbody><body name="box" pos="0 0 1"><freejoint/>'
                   '<geom type="box" size="0.1 0.2 0.3" mass="2"/></body></worldbody></mujoco>')
    rc, _, err = run(capsys, "derive", str(xml))
    assert rc == 2 and "one rigid body on the free-flyer 'box_free'" in one_error(err)
