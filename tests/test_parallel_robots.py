"""The Delta robot and the five-bar (built-ins), and a fixed-base leg on a point contact, against
independent references:

* Pinocchio's constrained dynamics (CONTACT_3D rigid constraint models, LOCAL_WORLD_ALIGNED) on models
  built from the specs' constants (tests/pin_constraints.py): ``qdd`` and ``lambda`` to 1e-9 relative;
* the Delta's closed forms (inverse kinematics as three planar problems, forward kinematics as the
  intersection of three spheres) equal Newton's assembly to 1e-12 on seeded random platform positions,
  Newton converging in at most 6 iterations from a seed within 0.1 rad;
* the inverse dynamics of the parallel robot: ``tau_actuated`` for a motion of the platform makes the
  constrained forward dynamics reproduce that motion (only the shoulders torqued).
The contacts of a quadruped need a floating base: here a fixed-base 3-DoF leg whose foot is held by a
point contact (``contacts=["foot"]``), 0 DoF left, and a 4-DoF leg (1 DoF left); a pose contact
(CONTACT_6D) on the Panda's flange, its self-motion left.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import symkin
from symkin.constraints import closed_form as cf

from pin_constraints import constrained_dynamics, constraint_models, pinocchio_model

SEED = 77


def _close(a, b, rel=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.max(np.abs(a - b)) <= rel * max(1.0, float(np.max(np.abs(b)))), (a, b)


@pytest.fixture(scope="module")
def delta():
    r = symkin.load("delta")
    v = {s.name: x for s, x in r.parameters.items()}
    dims = (v["sB"] / (2 * math.sqrt(3)), v["sP"] / (2 * math.sqrt(3)), v["L"], v["l"])
    return r, dims


def _platform(rng):
    return np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-1.3, -0.9)])


def test_delta_closed_forms_equal_newton(delta):
    r, dims = delta
    rng = np.random.default_rng(SEED)
    for _ in range(8):
        p = _platform(rng)
        theta = cf.delta_ik(*dims, p)
        np.testing.assert_allclose(cf.delta_fk(*dims, theta), p, atol=1e-12)
        exact = symkin.assemble(r, theta)               # from the default start
        np.testing.assert_allclose(exact[9:], p, atol=1e-12)
        got = symkin.assemble(r, theta, seed=exact + rng.uniform(-0.1, 0.1, r.n) * (np.arange(r.n) < 9), full=True)
        assert got.iterations <= 6
        np.testing.assert_allclose(got.q, exact, atol=1e-12)


def _pin_check(robot, q, v, tau):
    model, frames = pinocchio_model(robot)
    cms = constraint_models(robot, model, frames)
    ddq, lam = constrained_dynamics(model, cms, q, v, tau, mu=1e-12)
    return ddq, lam


def test_delta_qdd_and_lambda_equal_pinocchio(delta):
    r, dims = delta
    rng = np.random.default_rng(SEED + 1)
    qdd, lam = r.numeric("qdd"), r.numeric("constraint_forces")
    S = r.numeric("null_space")
    for _ in range(3):
        q = symkin.assemble(r, cf.delta_ik(*dims, _platform(rng)))
        v = (S(q) @ rng.normal(size=3)).ravel()
        tau = np.concatenate([rng.normal(size=3) * 5, np.zeros(9)])
        ddq, lam_pin = _pin_check(r, q, v, tau)
        _close(qdd(q, v, tau), ddq)
        _close(lam(q, v, tau), lam_pin)


def test_delta_constraint_jacobian_is_the_derivative_of_the_residual(delta):
    """Phi_q of the generated functions (the geometric form, v - p x w of the joints' world twists) is
    d phi / dq: central differences of phi at seeded random, unassembled configurations (1e-7)."""
    r, _ = delta
    phi, Phi = r.numeric("constraint"), r.numeric("constraint_jacobian")
    rng = np.random.default_rng(SEED + 3)
    h = 1e-6
    for _ in range(3):
        q = rng.uniform(-1, 1, r.n)
        fd = np.column_stack([(np.ravel(phi(q + h * e)) - np.ravel(phi(q - h * e))) / (2 * h) for e in np.eye(r.n)])
        np.testing.assert_allclose(Phi(q), fd, atol=1e-7)


def test_delta_inverse_dynamics_of_a_platform_motion(delta):
    """tau_actuated for q(t) of a platform circle; the forward dynamics with those shoulder torques gives
    back the platform's acceleration (1e-8: finite differences are not used, only the two models)."""
    r, dims = delta
    qdd, tau_a, S, gamma = r.numeric("qdd"), r.numeric("tau_actuated"), r.numeric("null_space"), r.numeric("constraint_bias")
    Phi = r.numeric("constraint_jacobian")
    q = symkin.assemble(r, cf.delta_ik(*dims, [0.1, 0.05, -1.1]))
    # a consistent velocity and acceleration from the shoulders'
    v = (S(q) @ np.array([0.4, -0.3, 0.2])).ravel()
    ind = [0, 3, 6]
    dep = [k for k in range(12) if k not in ind]
    a = np.zeros(12)
    a[ind] = [1.0, -2.0, 0.5]
    P = Phi(q)
    a[dep] = np.linalg.solve(P[:, dep], gamma(q, v) - P[:, ind] @ a[ind])
    ta = tau_a(q, v, a)
    tau = np.zeros(12)
    tau[ind] = ta
    _close(qdd(q, v, tau), a, 1e-8)


def test_fivebar_qdd_and_lambda_equal_pinocchio():
    r = symkin.load("fivebar")
    rng = np.random.default_rng(SEED + 2)
    qdd, lam, S = r.numeric("qdd"), r.numeric("constraint_forces"), r.numeric("null_space")
    for _ in range(3):
        q = symkin.assemble(r, rng.uniform(-0.5, 0.5, 2) + [0.3, -0.3], seed=[0.3, -0.8, -0.3, 0.8])
        v = (S(q) @ rng.normal(size=2)).ravel()
        tau = np.array([rng.normal(), 0, rng.normal(), 0])
        ddq, lam_pin = _pin_check(r, q, v, tau)
        _close(qdd(q, v, tau), ddq)
        assert abs(lam_pin[2]) < 1e-9          # the out-of-plane row (axes: [x, y] here)
        _close(lam(q, v, tau), lam_pin[:2])


LEG = """name: leg
convention: dh
gravity: [0, 0, -9.81]
joints:
  - {name: hip_yaw, a: 0.05, alpha: pi/2, d: 0.3, theta: 0, limits: [-1, 1],
     link: {mass: 1.0, com: [-0.02, 0, 0], inertia: [0.002, 0.002, 0.002, 0, 0, 0]}}
  - {name: hip_pitch, a: 0.25, alpha: 0, d: 0, theta: 0, limits: [-2, 2],
     link: {mass: 0.8, com: [-0.12, 0, 0], inertia: [0.001, 0.005, 0.005, 0, 0, 0]}}
  - {name: knee, a: 0.25, alpha: 0, d: 0, theta: 0, limits: [-2.5, 2.5],
     link: {mass: 0.5, com: [-0.12, 0.01, 0], inertia: [0.001, 0.004, 0.004, 0, 0, 0]}}
"""


@pytest.mark.parametrize("extra", [False, True])
def test_a_leg_on_a_point_contact_equals_pinocchio(tmp_path, extra):
    text = LEG
    if extra:                                  # a 4th joint (an ankle): 1 DoF left on the contact
        text += ("  - {name: ankle, a: 0.05, alpha: 0, d: 0, theta: 0, limits: [-1, 1],\n"
                 "     link: {mass: 0.2, com: [-0.02, 0, 0], inertia: [0.0002, 0.0002, 0.0002, 0, 0, 0]}}\n")
    path = tmp_path / "leg.yaml"
    path.write_text(text)
    bent = np.array([0.2, 0.5, -1.0, 0.3][: 4 if extra else 3])
    foot = symkin.load(str(path)).numeric("fk")(bent)[:3, 3]       # the foot on the ground there
    r = symkin.load(str(path), contacts={"tool": foot.tolist()})
    assert [c.name for c in r.constraints] == ["contact_tool"]
    rng = np.random.default_rng(SEED + 3)
    q, S = bent, None
    if extra:
        S = r.numeric("null_space")(q)
    v = np.zeros(r.n) if S is None else (S @ rng.normal(size=1)).ravel()
    tau = rng.normal(size=r.n)
    ddq, lam_pin = _pin_check(r, q, v, tau)
    _close(r.numeric("qdd")(q, v, tau), ddq)
    _close(r.numeric("constraint_forces")(q, v, tau), lam_pin)


def test_a_pose_contact_on_a_seven_joint_arm_equals_pinocchio():
    """The Panda's flange welded where it is at a bent pose (a `pose` contact: 6 rows, the self-motion
    left): qdd and the contact wrench lambda = [f; m] vs Pinocchio's CONTACT_6D, LOCAL_WORLD_ALIGNED
    (friction left out: Pinocchio's model has none)."""
    bent = np.array([0.3, -0.5, 0.2, -1.8, 0.1, 1.4, 0.5])
    foot = symkin.load("panda").numeric("fk")(bent)[:3, 3]
    r = symkin.load("panda", contacts={"tool:pose": foot.tolist()})
    # the contact's orientation is the flange's at q = 0: make it the bent pose's (the weld holds it there)
    import sympy as sp
    T = r.numeric("fk")(bent)
    r.constraints[0].b_offset = sp.Matrix(T.tolist())
    r.memo = type(r.memo)()
    rng = np.random.default_rng(SEED + 4)
    S = r.numeric("null_space")(bent)
    assert S.shape == (7, 1) and np.max(np.abs(r.numeric("constraint")(bent))) < 1e-12
    v = (S @ rng.normal(size=1)).ravel()
    tau = rng.normal(size=7)
    ddq, lam_pin = _pin_check(r, bent, v, tau)
    _close(r.numeric("qdd", friction=False)(bent, v, tau), ddq)
    _close(r.numeric("constraint_forces", friction=False)(bent, v, tau), lam_pin)
