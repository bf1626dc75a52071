"""The dynamic regressor: ``Y pi = tau`` and Y against Pinocchio's ``computeJointTorqueRegressor``.

* ``Y(q, qd, qdd) pi = tau(q, qd, qdd)`` (friction and rotor inertia included) at seeded random states
  for every built-in and every example-robot-data arm, to 1e-10 relative to max(1, |tau|); ``tau``
  is symkin's RNEA, itself checked against Pinocchio in test_dynamics_pinocchio.py;
* symbolically (SymPy) on planar2r, planar3r and scara: ``Y pi - tau`` expands to 0;
* ``Y`` against Pinocchio's regressor, whose ten columns per joint are ``m, mc, Ixx, Ixy, Iyy, Ixz,
  Iyz, Izz`` at the joint frame: on the URDF arms (Pinocchio's joint frame is the URDF link frame,
  symkin's link frame) directly, and on the built-ins through a Pinocchio model built joint by joint
  through its API from the spec's constant transforms (the joint-frame regressor, and the link-frame
  one through the 10 x 10 change of frame); to 1e-10 relative to max(1, |Y_pin|);
* trees and mimic joints: a random tree (tests/test_trees.py) against Pinocchio, mimic bodies
  projected by ``G^T`` as ``tau`` is.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest
import robot_data
import sympy as sp
from robot_data import ARMS

import symkin
from symkin.identification import parameters as par
from symkin.identification.regressor import joint_frame_function
from symkin.io.load import builtin_names
from symkin.io.urdf import load_urdf_text

pin = pytest.importorskip("pinocchio")

TOL = 1e-10
SEED = 1010


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@functools.cache
def arm(arm_id):
    """``(robot, Pinocchio model)`` of an example-robot-data arm (the model of the same bodies)."""
    _, relpath, base, tip = next(a for a in ARMS if a[0] == arm_id)
    text = robot_data.urdf(relpath).read_text()
    robot = load_urdf_text(text, origin=relpath, base=base, tip=tip)
    model = robot_data.reduced_pinocchio_model(text, base, robot.tips)    # the whole robot, locks as symkin's
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    return robot, model


#: built-ins whose revolute axes do not pass through their joint frames' origins (the trees of the
#: closed mechanisms, written with offsets): Pinocchio's revolute joints turn about an axis through the
#: joint frame's origin, so no Pinocchio model has their joint-frame parameters. Their tau = Y pi
#: identity is checked with every other built-in's.
OFF_AXIS = {"delta", "fivebar"}
PINOCCHIO_BUILTINS = [n for n in builtin_names() if n not in OFF_AXIS]


@functools.cache
def builtin(name):
    """A built-in robot, loaded once for these tests (its functions are cached on it)."""
    return symkin.load(name)


def pinocchio_of(robot):
    """A Pinocchio model of a symkin robot built joint by joint through Pinocchio's API: the joint at
    ``post_parent pre_i`` of its parent joint, the body inertial at ``post_i`` (the link frame) of
    the joint frame. Joint axes must pass through the joint frame's origin (DH, MDH, URDF)."""
    vals = robot.parameter_values
    model = pin.Model()
    model.gravity.linear = np.array(robot.gravity.subs(vals), dtype=float).ravel()
    ids = []

    def num(M):
        return np.array(sp.Matrix(M).subs(vals).evalf(), dtype=float)
    for i, j in enumerate(robot.joints):
        K = num((robot.base if j.parent < 0 else robot.joints[j.parent].post) * j.pre)
        tw = num(j.twist).ravel()
        if j.type.value == "prismatic":
            jm = pin.JointModelPrismaticUnaligned(tw[:3])
        else:
            assert np.allclose(tw[:3], 0), f"{robot.name}.{j.name}: axis off the joint frame's origin"
            jm = pin.JointModelRevoluteUnaligned(tw[3:])
        jid = model.addJoint(0 if j.parent < 0 else ids[j.parent], jm, pin.SE3(K[:3, :3], K[:3, 3]), j.name)
        P = num(j.post)
        inertia = pin.Inertia(float(sp.sympify(j.link.mass).subs(vals)), num(j.link.com).ravel(), num(j.link.inertia))
        model.appendBodyToJoint(jid, inertia, pin.SE3(P[:3, :3], P[:3, 3]))
        ids.append(jid)
    return model


def pinocchio_regressor(robot, model, q, qd, qdd):
    """Pinocchio's regressor in symkin's row order and, per body, symkin's ten-column order."""
    from test_dynamics_pinocchio import pinocchio_state
    data = model.createData()
    qp, cols = pinocchio_state(robot, model, q)
    v, a = np.zeros(model.nv), np.zeros(model.nv)
    v[cols], a[cols] = qd, qdd
    Yp = pin.computeJointTorqueRegressor(model, data, qp, v, a)[cols, :]
    out = np.zeros((robot.n, 10 * len(robot.joints)))
    for i, j in enumerate(robot.joints):
        jid = model.getJointId(j.name)
        out[:, 10 * i:10 * i + 10] = Yp[:, 10 * (jid - 1) + np.array(par.PINOCCHIO_ORDER)]
    return out


def body_columns(robot):
    return [c for cols in par.layout(robot).body for c in cols]


def random_state(robot, rng):
    lo = np.maximum(np.array(robot.lower), -np.pi)
    hi = np.minimum(np.array(robot.upper), np.pi)
    return rng.uniform(lo, hi), rng.uniform(-2, 2, robot.n), rng.uniform(-2, 2, robot.n)


def check_identity(robot, states=4):
    f, tau = robot.numeric("regressor"), robot.numeric("tau")
    pi = par.numeric_values(robot)
    rng = np.random.default_rng(SEED)
    for _ in range(states):
        q, qd, qdd = random_state(robot, rng)
        assert rel(f(q, qd, qdd) @ pi, tau(q, qd, qdd)) < TOL


@pytest.mark.parametrize("name", builtin_names())
def test_regressor_times_standard_parameters_is_tau_builtin(name):
    check_identity(builtin(name))


@pytest.mark.parametrize("arm_id", [a[0] for a in ARMS])
def test_regressor_times_standard_parameters_is_tau_urdf(arm_id):
    check_identity(arm(arm_id)[0])


@pytest.mark.parametrize("arm_id", [a[0] for a in ARMS])
def test_regressor_matches_pinocchio_urdf(arm_id):
    robot, model = arm(arm_id)
    f = robot.numeric("regressor")
    rng = np.random.default_rng(SEED + 1)
    for _ in range(3):
        q, qd, qdd = random_state(robot, rng)
        Y = f(q, qd, qdd)
        assert rel(Y[:, body_columns(robot)], pinocchio_regressor(robot, model, q, qd, qdd)) < TOL


@pytest.mark.parametrize("name", PINOCCHIO_BUILTINS)
def test_regressor_matches_pinocchio_builtin(name):
    """The joint-frame regressor is Pinocchio's; the link-frame one is it times the change of frame."""
    robot = builtin(name)
    model = pinocchio_of(robot)
    fj, f = joint_frame_function(robot), robot.numeric("regressor")
    T = np.array(par.link_to_joint(robot, numeric=True).evalf(), dtype=float)
    cols = body_columns(robot)
    rng = np.random.default_rng(SEED + 2)
    for _ in range(3):
        q, qd, qdd = random_state(robot, rng)
        Yp = pinocchio_regressor(robot, model, q, qd, qdd)
        Yj = np.asarray(fj(q, qd, qdd))
        assert rel(Yj[:, cols], Yp) < TOL
        assert rel(f(q, qd, qdd), Yj @ T) < TOL


@pytest.mark.parametrize("name", ["planar2r", "planar3r", "scara"])
def test_symbolic_regressor_is_exact(name):
    robot = symkin.load(name)
    _, pi = robot.standard_parameters()
    pythagoras = {sp.sin(x) ** 2: 1 - sp.cos(x) ** 2 for x in robot.q}
    diff = (robot.regressor() * sp.Matrix(pi) - robot.inverse_dynamics()).applyfunc(
        lambda e: sp.expand(sp.expand(e).subs(pythagoras)))
    assert diff == sp.zeros(robot.n, 1)


def test_standard_parameters_names_and_values():
    robot = symkin.load("planar2r")
    names, vals = robot.standard_parameters()
    assert names[:14] == ["m_1", "mx_1", "my_1", "mz_1", "Ixx_1", "Ixy_1", "Ixz_1", "Iyy_1", "Iyz_1", "Izz_1",
                          "Ia_1", "fv_1", "fc_1", "off_1"]
    assert len(names) == 28 and robot.function("regressor").size_out(0) == (2, 28)
    m1, lc1, a1, I1 = (robot.symbol(k) for k in ("m1", "lc1", "a1", "I1"))
    # first moment m c, inertia about the frame origin (parallel axis), link frame 1 at the elbow
    assert sp.expand(vals[1] - m1 * (lc1 - a1)) == 0
    assert sp.expand(vals[9] - (I1 + m1 * (lc1 - a1) ** 2)) == 0
    assert sp.expand(vals[7] - m1 * (lc1 - a1) ** 2) == 0


def test_asymmetric_coulomb_maps_to_fc_and_offset():
    robot = symkin.load("puma560")
    import dataclasses
    robot.joints = [dataclasses.replace(j, coulomb_negative=j.coulomb * sp.Rational(1, 2),
                                        friction_offset=sp.Float(0.3)) for j in robot.joints]
    robot.memo = type(robot.memo)()
    names, vals = robot.standard_parameters(numeric=True)
    k = names.index("fc_2")
    cp = float(robot.joints[1].coulomb.subs(robot.parameter_values))
    assert float(vals[k]) == pytest.approx(0.75 * cp) and float(vals[k + 1]) == pytest.approx(0.3 + 0.25 * cp)
    check_identity(robot)        # random states move every joint (qd != 0)


def test_tree_and_mimic_regressor_match_pinocchio():
    from test_trees import build
    robot, model, G, o = build([-1, 0, 1, 2, 1, 0, 5], seed=3, mimic={4: (1, 0.7, 0.1)})
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    data = model.createData()
    f = robot.numeric("regressor")
    check_identity(robot)
    rng = np.random.default_rng(SEED + 3)
    cols = body_columns(robot)
    for _ in range(3):
        q, qd, qdd = rng.uniform(-2, 2, (3, robot.n))
        Yp = pin.computeJointTorqueRegressor(model, data, G @ q + o, G @ qd, G @ qdd)
        order = np.concatenate([10 * k + np.array(par.PINOCCHIO_ORDER) for k in range(len(robot.joints))])
        assert rel(f(q, qd, qdd)[:, cols], G.T @ Yp[:, order]) < TOL
