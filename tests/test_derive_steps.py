"""``symkin derive ROBOT --steps``: the worked Euler-Lagrange derivation (issue 28).

Each step is checked against the quantity it leads to, computed another way (the recursive
``M`` and ``tau`` of :mod:`symkin.dynamics.recursive`), and against the textbook examples:
the one-link arm driven through a gearbox of the course notes and Spong, Hutchinson &
Vidyasagar's two-link planar elbow (Robot Modeling and Control, §7.4.2)."""
from __future__ import annotations

import json

import numpy as np
import pytest
import sympy as sp

import symkin
from helpers import run
from symkin.io.spec import load_spec_text
from symkin.report import lagrange_steps
from symkin.report.derivation import Options, derive

# the course notes' single link through a gear of ratio r: the link hangs down at q = 0 (frame 0
# a length l above the base, so that P = 0 there), mass M at distance l, Jc about its centre
GEARED = """
name: geared_pendulum
convention: dh
parameters: {l: 0.3, M: 1.5, Jc: 0.01, Jm: 2.0e-5, r: 100.0}
gravity: [0, -9.81, 0]
base: {xyz: [0, l, 0]}
joints:
  - name: q
    type: revolute
    a: l
    alpha: 0
    d: 0
    theta: -pi/2
    link: {mass: M, com: [0, 0, 0], inertia: [0, 0, Jc, 0, 0, 0]}
    motor: {inertia: Jm, gear_ratio: r}
"""


def _zero(e):
    e = sp.expand(sp.expand_trig(sp.sympify(e)))
    return sp.simplify(e) == 0


def _at_random_states(robot, exprs, count=4, seed=28):
    """Values of ``exprs`` at seeded random states and the spec's parameter values: an array (count x len)."""
    vals = robot.parameter_values
    args = list(robot.q) + list(robot.qd) + list(robot.qdd) + list(vals)
    f = sp.lambdify(args, [sp.sympify(e) for e in exprs], "math", cse=True)    # shared subtrees printed once
    rng = np.random.default_rng(seed)
    return np.array([f(*rng.uniform(-2, 2, 3 * robot.n), *[float(v) for v in vals.values()]) for _ in range(count)])


def _equations(result):
    return dict(result.document.data["equations"])


@pytest.fixture(scope="module")
def planar2r():
    return symkin.load("planar2r")


@pytest.fixture(scope="module")
def planar2r_steps(planar2r):
    return derive(planar2r, ["steps"], Options())


def test_raw_steps_sum_to_M_and_tau(planar2r):
    """Σ K_i (from the link Jacobians) = ½ q̇ᵀ M q̇ with the recursive M; the assembled τ_k = RNEA's tau."""
    r = planar2r
    s = lagrange_steps.steps(r)
    M = r.mass_matrix()                       # CRBA (method="rnea"), not the link Jacobians
    tau = r.inverse_dynamics()                # RNEA, with friction
    ours = [sp.Add(*s.K) + sp.Add(*s.K_motor), sp.Add(*s.P)] + [s.tau(k) for k in range(r.n)]
    theirs = [(r.qd.T * M * r.qd)[0, 0] / 2, r.potential_energy()] + list(tau)
    a, b = _at_random_states(r, ours), _at_random_states(r, theirs)
    assert np.allclose(a, b, rtol=1e-12, atol=1e-12) and np.abs(b).max() > 1


def test_spong_two_link_elbow(planar2r, planar2r_steps):
    """The printed K, P and equations of motion are Spong, Hutchinson & Vidyasagar's (§7.4.2, l_1 = a_1):

    d11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I1 + I2
    d12 = d21 = m2 (lc2² + l1 lc2 cos q2) + I2,   d22 = m2 lc2² + I2,   K = ½ Σ d_ij q̇_i q̇_j
    P = (m1 lc1 + m2 l1) g sin q1 + m2 lc2 g sin(q1 + q2)
    h = −m2 l1 lc2 sin q2
    τ1 = d11 q̈1 + d12 q̈2 + h q̇2² + 2 h q̇1 q̇2 + φ1,   φ1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2)
    τ2 = d21 q̈1 + d22 q̈2 − h q̇1² + φ2,               φ2 = m2 lc2 g cos(q1 + q2)
    """
    p = planar2r.symbols
    m1, m2, l1, lc1, lc2, I1, I2 = (p[k] for k in ("m1", "m2", "a1", "lc1", "lc2", "I1", "I2"))
    q1, q2 = planar2r.q
    qd1, qd2 = planar2r.qd
    qdd1, qdd2 = planar2r.qdd
    g = sp.Float(9.81)
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2
    d22 = m2 * lc2**2 + I2
    K = (d11 * qd1**2 + 2 * d12 * qd1 * qd2 + d22 * qd2**2) / 2
    P = (m1 * lc1 + m2 * l1) * g * sp.sin(q1) + m2 * lc2 * g * sp.sin(q1 + q2)
    h = -m2 * l1 * lc2 * sp.sin(q2)
    phi1 = (m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2)
    phi2 = m2 * lc2 * g * sp.cos(q1 + q2)
    tau1 = d11 * qdd1 + d12 * qdd2 + h * qd2**2 + 2 * h * qd1 * qd2 + phi1
    tau2 = d12 * qdd1 + d22 * qdd2 - h * qd1**2 + phi2
    eq = _equations(planar2r_steps)
    assert _zero(eq["K"] - K)
    assert _zero(eq["P"] - P)
    assert _zero(eq["steps_tau[1]"] - tau1)
    assert _zero(eq["steps_tau[2]"] - tau2)
    # the intermediate steps: ∂L/∂q̇_1 = d11 q̇1 + d12 q̇2, its time derivative, ∂L/∂q_2 = ½ q̇ᵀ ∂D/∂q2 q̇ − ∂P/∂q2
    assert _zero(eq["dL_dqd[1]"] - (d11 * qd1 + d12 * qd2))
    assert _zero(eq["ddt_dL_dqd[1]"] - (d11 * qdd1 + d12 * qdd2 + sp.diff(d11, q2) * qd2 * qd1
                                         + sp.diff(d12, q2) * qd2 * qd2))
    assert _zero(eq["dL_dq[2]"] - (sp.diff(K, q2) - sp.diff(P, q2)))
    # each link's energies add up to them
    assert _zero(eq["K[1]"] + eq["K[2]"] - K) and _zero(eq["P[1]"] + eq["P[2]"] - P)
    out = planar2r_steps.text()
    assert "K_1 = ½ ((I_1 + lc_1² m_1) q̇_1²)" in out
    assert "P_1 = 9.81 lc_1 m_1 s_1" in out
    assert "τ_2 = (I_2 + a_1 lc_2 m_2 c_2 + lc_2² m_2) q̈_1 + (I_2 + lc_2² m_2) q̈_2 + a_1 lc_2 m_2 s_2 q̇_1²" in out


def test_geared_link_of_the_course_notes():
    """I = r² J_m + J_L (J_L = Jc + M l², the link about its joint), P = M g l (1 − cos q),
    I q̈ + M g l sin q = τ."""
    robot = load_spec_text(GEARED)
    p = robot.symbols
    l, M, Jc, Jm, r = (p[k] for k in ("l", "M", "Jc", "Jm", "r"))
    q, = robot.q
    qd, = robot.qd
    qdd, = robot.qdd
    g = sp.Float(9.81)
    I = r**2 * Jm + (Jc + M * l**2)
    eq = _equations(derive(robot, ["steps"], Options()))
    assert _zero(eq["K_motor[1]"] - r**2 * Jm * qd**2 / 2)
    assert _zero(eq["K"] - I * qd**2 / 2)
    assert _zero(eq["P"] - M * g * l * (1 - sp.cos(q)))
    assert _zero(eq["steps_tau[1]"] - (I * qdd + M * g * l * sp.sin(q)))
    assert _zero(eq["steps_tau[1]"] - robot.inverse_dynamics()[0])


@pytest.mark.parametrize("fmt", ["text", "latex", "markdown", "json"])
def test_every_format(planar2r_steps, fmt):
    out = planar2r_steps.render(fmt)
    if fmt == "json":
        data = json.loads(out)
        assert data["sections"] == ["fk_steps", "jacobian_steps", "statics", "steps"]
        names = [e["name"] for e in data["equations"]]
        assert {"K[1]", "P[2]", "K", "P", "dL_dqd[2]", "ddt_dL_dqd[2]", "dL_dq[2]", "steps_tau[2]"} <= set(names)
        assert "Jv_c2" in data["quantities"]
        return
    key = {"text": "∂L/∂q̇_1", "latex": r"\frac{\partial L}{\partial \dot{q}_{1}}",
           "markdown": r"\frac{\partial L}{\partial \dot{q}_{1}}"}[fmt]
    assert key in out, out[:3000]
    assert "Worked solution" in out


def test_cli_steps(capsys):
    rc, out, err = run(capsys, "derive", "planar2r", "--steps", "--quiet")
    assert rc == 0 and "τ_1 = " in out and "J_v,c2" in out and "M(q) =" not in out


def test_puma560_is_bounded_and_says_what_it_skipped():
    """At 6 DoF the energies are printed link by link where they fit the budget (K_6 does not) and the
    joint steps are written in the elements of M; the raw Σ K_i still equals ½ q̇ᵀ M q̇ numerically."""
    robot = symkin.load("puma560")
    res = derive(robot, ["steps"], Options())
    skipped = res.document.data["steps_skipped"]
    assert "K_6" in skipped and "the joint steps written out" in skipped
    out = res.text()
    assert "K_6 is over the size budget" in out and "Σ_j M_kj q̈_j" in out
    eq = _equations(res)
    s = lagrange_steps.steps(robot)
    # the raw energies, and the printed K_1..K_5, against ½ q̇ᵀ M q̇ of the compiled recursive M
    vals = _at_random_states(robot, [sp.Add(*s.K, *s.K_motor)] + s.K[:5] + [eq[f"K[{i + 1}]"] for i in range(5)])
    rng = np.random.default_rng(28)                   # the states of _at_random_states
    Mf = robot.function("M")
    for row in vals:
        x = rng.uniform(-2, 2, 18)
        qv, qdv = x[:6], x[6:12]
        assert np.isclose(row[0], 0.5 * qdv @ np.array(Mf(qv)) @ qdv, rtol=1e-10)
        assert np.allclose(row[1:6], row[6:11], rtol=1e-9, atol=1e-12)
