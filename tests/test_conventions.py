"""One robot, four descriptions: DH, modified DH, product of exponentials and URDF.

The arm is a 4-DoF RRPR with twisted links (alpha = pi/2, -pi/2, pi/3) and a prismatic
third joint with a theta offset. Standard DH table (Spong, ``A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)``):

    i  type       a     alpha   d          theta
    1  revolute   0.1   pi/2    0.4        q1
    2  revolute   0.5   0       0          q2
    3  prismatic  0     -pi/2   0.2 + q3   pi/2
    4  revolute   0.05  pi/3    0.1        q4

The other three descriptions are written out by hand from it:

* modified DH (Craig, ``Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``): the same numbers shifted
  down one row, and the last ``Tx(a4) Rx(alpha4)`` as the tool (``Tx`` and ``Rx`` commute);
* PoE: the joint axes ``z_{i-1}`` through the origins ``o_{i-1}`` of the DH frames at q = 0,
  and the home pose ``M = T_0^4(0)``;
* URDF: every joint origin is the modified-DH transform of its row (``Trans(a, 0, 0) Rx(alpha)
  Rz(theta) Tz(d)`` as xyz/rpy), the tool a fixed joint.

All four must give the same tool pose and the same Jacobians in the base, space and body
frames. Tolerance 1e-12: the descriptions differ only in how pi/2 is rounded
(``1.5707963267948966`` in the URDF) and in the order of double-precision products.

The second half checks the Jacobians against finite differences of FK (hypothesis).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symkin.io.spec import load_spec_text
from symkin.io.urdf import load_urdf_text

TOL = 1e-12
FRAMES = ("base", "space", "body")

DH = """
name: rrpr
convention: dh
joints:
  - {name: q1, type: revolute,  a: 0.1,  alpha: pi/2,  d: 0.4, theta: 0}
  - {name: q2, type: revolute,  a: 0.5,  alpha: 0,     d: 0,   theta: 0}
  - {name: q3, type: prismatic, a: 0,    alpha: -pi/2, d: 0.2, theta: pi/2, limits: [-0.1, 0.3]}
  - {name: q4, type: revolute,  a: 0.05, alpha: pi/3,  d: 0.1, theta: 0}
"""

MDH = """
name: rrpr
convention: mdh
tool: {xyz: [0.05, 0, 0], rpy: [pi/3, 0, 0]}
joints:
  - {name: q1, type: revolute,  alpha: 0,     a: 0,   theta: 0,    d: 0.4}
  - {name: q2, type: revolute,  alpha: pi/2,  a: 0.1, theta: 0,    d: 0}
  - {name: q3, type: prismatic, alpha: 0,     a: 0.5, theta: pi/2, d: 0.2}
  - {name: q4, type: revolute,  alpha: -pi/2, a: 0,   theta: 0,    d: 0.1}
"""

# DH frames at q = 0: o1 = (0.1, 0, 0.4), z1 = z2 = -y; o3 = (0.6, -0.2, 0.4), z3 = -x;
# o4 = (0.5, -0.2, 0.45), R4 = [x3 y3 z3] Rx(pi/3) with x3 = z, y3 = y, z3 = -x.
POE = """
name: rrpr
convention: poe
home:
  matrix:
    - [0, -sqrt(3)/2, -1/2,        0.5]
    - [0, 1/2,        -sqrt(3)/2, -0.2]
    - [1, 0,          0,           0.45]
    - [0, 0,          0,           1]
joints:
  - {name: q1, type: revolute,  axis: [0, 0, 1],  point: [0, 0, 0]}
  - {name: q2, type: revolute,  axis: [0, -1, 0], point: [0.1, 0, 0.4]}
  - {name: q3, type: prismatic, axis: [0, -1, 0]}
  - {name: q4, type: revolute,  axis: [-1, 0, 0], point: [0.6, -0.2, 0.4]}
"""

URDF = """<?xml version="1.0"?>
<robot name="rrpr">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="tool"/>
  <joint name="q1" type="continuous">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="q2" type="continuous">
    <parent link="l1"/><child link="l2"/><origin xyz="0.1 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="q3" type="prismatic">
    <parent link="l2"/><child link="l3"/><origin xyz="0.5 0 0.2" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.3" effort="100" velocity="1"/>
  </joint>
  <joint name="q4" type="continuous">
    <parent link="l3"/><child link="l4"/><origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="l4"/><child link="tool"/><origin xyz="0.05 0 0" rpy="1.0471975511965976 0 0"/>
  </joint>
</robot>
"""


def load_all():
    return {"dh": load_spec_text(DH), "mdh": load_spec_text(MDH), "poe": load_spec_text(POE),
            "urdf": load_urdf_text(URDF)}


@pytest.fixture(scope="module")
def robots():
    return load_all()


@pytest.fixture(scope="module")
def functions(robots):
    return {k: {"fk": r.function("fk"), **{f: r.function("jacobian", frame=f) for f in FRAMES}}
            for k, r in robots.items()}


def dh_reference(q):
    """The DH table above in plain NumPy."""
    def A(theta, d, a, alpha):
        ct, st_, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        return np.array([[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_],
                         [0, sa, ca, d], [0, 0, 0, 1]])
    return (A(q[0], 0.4, 0.1, math.pi / 2) @ A(q[1], 0, 0.5, 0) @ A(math.pi / 2, 0.2 + q[2], 0, -math.pi / 2)
            @ A(q[3], 0.1, 0.05, math.pi / 3))


def configurations(count=8, seed=7):
    rng = np.random.default_rng(seed)
    return [np.r_[rng.uniform(-math.pi, math.pi, 2), rng.uniform(-0.1, 0.3), rng.uniform(-math.pi, math.pi)]
            for _ in range(count)]


def test_same_dof_and_joint_types(robots):
    for k, r in robots.items():
        assert r.n == 4, k
        assert [j.type.value for j in r.joints] == ["revolute", "revolute", "prismatic", "revolute"], k


def test_home_pose_is_the_poe_home(functions):
    M = np.array([[0, -math.sqrt(3) / 2, -0.5, 0.5], [0, 0.5, -math.sqrt(3) / 2, -0.2], [1, 0, 0, 0.45], [0, 0, 0, 1]])
    assert np.abs(dh_reference(np.zeros(4)) - M).max() < TOL        # the hand derivation of the PoE data
    for k, f in functions.items():
        assert np.abs(np.array(f["fk"](np.zeros(4))) - M).max() < TOL, k


def test_same_forward_kinematics(functions):
    for q in configurations():
        ref = dh_reference(q)
        for k, f in functions.items():
            assert np.abs(np.array(f["fk"](q)) - ref).max() < TOL, (k, q)


@pytest.mark.parametrize("frame", FRAMES)
def test_same_jacobians(functions, frame):
    for q in configurations():
        ref = np.array(functions["dh"][frame](q))
        assert np.abs(ref).max() > 0.1
        for k in ("mdh", "poe", "urdf"):
            assert np.abs(np.array(functions[k][frame](q)) - ref).max() < TOL, (k, frame, q)


def test_symbolic_forward_kinematics_agree(robots):
    """The SymPy FK of the four descriptions, evaluated at one configuration."""
    q = configurations(1, seed=3)[0]
    ref = dh_reference(q)
    for k, r in robots.items():
        T = r.forward_kinematics(numeric=True).subs(dict(zip(r.q, q))).evalf()
        assert np.abs(np.array(T, dtype=float) - ref).max() < TOL, k


# ---------------------------------------------------------------------------
# J(q) qd against a central difference of FK along q(t) = q + t qd
#
# For the tool pose T(t) = (R, p): base frame  [dp/dt; vee(dR/dt R^T)],
# space frame vee(dT/dt T^-1) (the spatial twist), body frame vee(T^-1 dT/dt).
# Step h = 1e-6: truncation error h^2/6 |d^3T/dt^3| <= ~1e-12 * 8 for |qd| <= 2 and ~1 m
# levers; round-off ~ eps |T| / h ~ 2e-10. Measured max 5e-10 (600 random samples); tolerance 1e-8.

H = 1e-6
FD_TOL = 1e-8


def vee_twist(X):
    """[v; w] of a 4x4 se(3) matrix (its rotation block made exactly skew first)."""
    W = (X[:3, :3] - X[:3, :3].T) / 2
    return np.r_[X[:3, 3], W[2, 1], W[0, 2], W[1, 0]]


def finite_difference_twists(fk, q, qd):
    Tp, Tm, T = (np.array(fk(q + s * H * qd)) for s in (1, -1, 0))
    dT = (Tp - Tm) / (2 * H)
    Tinv = np.linalg.inv(T)
    R = T[:3, :3]
    base = np.r_[dT[:3, 3], vee_twist(np.block([[dT[:3, :3] @ R.T, np.zeros((3, 1))], [np.zeros((1, 4))]]))[3:]]
    return {"base": base, "space": vee_twist(dT @ Tinv), "body": vee_twist(Tinv @ dT)}


_ROBOTS = {}


def _fns(kind):
    if kind not in _ROBOTS:
        r = load_all()[kind]
        _ROBOTS[kind] = {"fk": r.function("fk"), **{f: r.function("jacobian", frame=f) for f in FRAMES}}
    return _ROBOTS[kind]


angle = st.floats(-math.pi, math.pi, allow_nan=False)
rate = st.floats(-2, 2, allow_nan=False)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(kind=st.sampled_from(["dh", "poe", "urdf"]), q=st.tuples(angle, angle, st.floats(-0.1, 0.3), angle),
       qd=st.tuples(rate, rate, rate, rate))
def test_jacobian_times_qd_is_the_derivative_of_fk(kind, q, qd):
    f = _fns(kind)
    q, qd = np.array(q), np.array(qd)
    fd = finite_difference_twists(f["fk"], q, qd)
    for frame in FRAMES:
        Jqd = np.array(f[frame](q)) @ qd
        assert np.abs(Jqd - fd[frame]).max() < FD_TOL, (frame, Jqd, fd[frame])
