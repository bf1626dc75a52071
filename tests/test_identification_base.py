"""Base parameters: their number, ``Y_b pi_b = tau``, and their closed forms.

* the number of rigid-body base parameters equals the rank of Pinocchio's regressor stacked over 200
  seeded random states (columns scaled to unit norm, singular values above 1e-9 of the largest), for
  every built-in (a Pinocchio model built through its API) and every example-robot-data arm;
* ``Y_b(q, qd, qdd) pi_b = tau`` to 1e-10 (friction and rotor columns included) on the same robots;
* planar2r: the textbook combinations (Spong's theta_1 = m1 lc1^2 + m2 (a1^2 + lc2^2) + I1 + I2,
  theta_2 = m2 a1 lc2, theta_3 = m2 lc2^2 + I2, and the gravity coefficients m1 lc1 + m2 a1, m2 lc2)
  in closed form;
* a modified-DH arm with symbolic geometry: the grouped parameters of links 3..n equal Khalil's
  grouping rules for revolute joints, applied recursively from the last link (written out here from
  Khalil & Dombre, "Modeling, Identification and Control of Robots", Sec. 12.x, independently of
  symkin's algorithm).
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from robot_data import ARMS
from test_identification_regressor import (
    SEED,
    arm,
    PINOCCHIO_BUILTINS,
    builtin,
    pinocchio_of,
    random_state,
    rel,
)

import symkin
from symkin.identification import parameters as par
from symkin.io.load import builtin_names
from symkin.io.spec import load_spec_text

pin = pytest.importorskip("pinocchio")


def pinocchio_rank(robot, model, states=200):
    from test_dynamics_pinocchio import pinocchio_state
    data = model.createData()
    rng = np.random.default_rng(SEED)
    rows = []
    for _ in range(states):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        qd, qdd = rng.uniform(-2, 2, (2, robot.n))
        qp, cols = pinocchio_state(robot, model, q)
        v, a = np.zeros(model.nv), np.zeros(model.nv)
        v[cols], a[cols] = qd, qdd
        rows.append(pin.computeJointTorqueRegressor(model, data, qp, v, a).copy())
    W = np.vstack(rows)
    norms = np.linalg.norm(W, axis=0)
    W = W[:, norms > 1e-9 * norms.max()]
    s = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
    return int(np.sum(s > 1e-9 * s[0]))


def check_base_regressor(robot):
    B = robot.base_parameters(numeric=True)
    f, tau = robot.numeric("base_regressor"), robot.numeric("tau")
    pib = B.numeric_values()
    assert f.function.size_out(0) == (robot.n, B.count)
    rng = np.random.default_rng(SEED + 5)
    for _ in range(4):
        q, qd, qdd = random_state(robot, rng)
        assert rel(f(q, qd, qdd) @ pib, tau(q, qd, qdd)) < 1e-10


@pytest.mark.parametrize("name", PINOCCHIO_BUILTINS)
def test_base_parameter_count_is_the_rank_builtin(name):
    robot = builtin(name)
    assert robot.base_parameters(numeric=True, friction=False, rotor=False).count == \
        pinocchio_rank(robot, pinocchio_of(robot))


@pytest.mark.parametrize("arm_id", [a[0] for a in ARMS])
def test_base_parameter_count_is_the_rank_urdf(arm_id):
    robot, model = arm(arm_id)
    assert robot.base_parameters(friction=False, rotor=False).count == pinocchio_rank(robot, model)


@pytest.mark.parametrize("name", builtin_names())
def test_base_regressor_times_base_parameters_is_tau_builtin(name):
    check_base_regressor(builtin(name))


@pytest.mark.parametrize("arm_id", [a[0] for a in ARMS])
def test_base_regressor_times_base_parameters_is_tau_urdf(arm_id):
    check_base_regressor(arm(arm_id)[0])


def test_planar2r_textbook_combinations():
    robot = symkin.load("planar2r")
    B = robot.base_parameters(friction=False, rotor=False)
    assert B.exact and B.count == 6
    val = dict(zip(B.names, B.values))
    m1, m2, a1, lc1, lc2, I1, I2 = (robot.symbol(k) for k in ("m1", "m2", "a1", "lc1", "lc2", "I1", "I2"))
    theta1 = m1 * lc1 ** 2 + m2 * (a1 ** 2 + lc2 ** 2) + I1 + I2
    theta2 = m2 * a1 * lc2
    theta3 = m2 * lc2 ** 2 + I2
    assert sp.expand(val["ZZ2"] - theta3) == 0
    assert sp.expand(a1 * val["MX2"] - theta2) == 0
    assert sp.expand(val["ZZ1R"] + val["ZZ2"] - theta1) == 0
    assert sp.expand(val["MX1R"] - (m1 * lc1 + m2 * a1)) == 0
    assert val["MY1"] == 0 and val["MY2"] == 0
    # in the standard parameters: ZZ2 is link 2's inertia about joint 2's axis (its link frame
    # sits at the far end, a2 along x2)
    e = dict(B.combinations)
    std = {str(s): s for s in par.symbols(robot)}
    Izz_2, mx_2, m_2, a2 = std["Izz_2"], std["mx_2"], std["m_2"], robot.symbol("a2")
    assert sp.expand(e["ZZ2"] - (Izz_2 + 2 * a2 * mx_2 + a2 ** 2 * m_2)) == 0
    assert set(B.no_effect) == {"M1", "MZ1", "XX1", "XY1", "XZ1", "YY1", "YZ1", "MZ2", "XX2", "XY2", "XZ2", "YY2", "YZ2"}
    # with the drives: IA1 joins ZZ1R, the others are base parameters of their own
    Bd = robot.base_parameters()
    assert Bd.count == 6 + 1 + 6
    assert sp.expand(dict(Bd.combinations)["ZZ1R"] - dict(B.combinations)["ZZ1R"] - std["Ia_1"]) == 0


KHALIL_ARM = """
name: khalil5
convention: mdh
parameters: {r1: 0.3, d2: 0.05, r2: 0.02, d3: 0.4, r3: 0.07, d4: 0.03, r4: 0.35, d5: 0.02, r5: 0.04}
gravity: [0, 0, -9.81]
joints:
  - {name: q1, type: revolute, a: 0, alpha: 0, d: r1, theta: 0, link: {mass: 1, com: [0.1, 0.1, 0.1], inertia: [1, 1, 1, 0, 0, 0]}}
  - {name: q2, type: revolute, a: d2, alpha: -pi/2, d: r2, theta: 0, link: {mass: 1, com: [0.1, 0.1, 0.1], inertia: [1, 1, 1, 0, 0, 0]}}
  - {name: q3, type: revolute, a: d3, alpha: pi/2, d: r3, theta: 0, link: {mass: 1, com: [0.1, 0.1, 0.1], inertia: [1, 1, 1, 0, 0, 0]}}
  - {name: q4, type: revolute, a: d4, alpha: -pi/2, d: r4, theta: 0, link: {mass: 1, com: [0.1, 0.1, 0.1], inertia: [1, 1, 1, 0, 0, 0]}}
  - {name: q5, type: revolute, a: d5, alpha: pi/2, d: r5, theta: 0, link: {mass: 1, com: [0.1, 0.1, 0.1], inertia: [1, 1, 1, 0, 0, 0]}}
"""


def khalil_grouping(n, alpha, d, r, std):
    """Khalil's general grouping rules for revolute joints (MDH: alpha_j, d_j, r_j of row j), applied
    from link n down to link 2, in standard-parameter symbols (``std[name]``). Returns {"XXR3": expr, ...}."""
    P = {}
    for j in range(1, n + 1):
        for k, name in zip(("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M"),
                          ("Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz", "mx", "my", "mz", "m")):
            P[k, j] = std[f"{name}_{j}"]
    for j in range(n, 1, -1):
        s, c = sp.sin(alpha[j]), sp.cos(alpha[j])
        YY, MZ, M = P["YY", j], P["MZ", j], P["M", j]
        P["XX", j] = P["XX", j] - YY
        P["XX", j - 1] += YY + 2 * r[j] * MZ + r[j] ** 2 * M
        P["XY", j - 1] += d[j] * s * (MZ + r[j] * M)
        P["XZ", j - 1] += -d[j] * c * (MZ + r[j] * M)
        P["YY", j - 1] += c ** 2 * YY + 2 * r[j] * c ** 2 * MZ + (d[j] ** 2 + r[j] ** 2 * c ** 2) * M
        P["YZ", j - 1] += c * s * (YY + 2 * r[j] * MZ + r[j] ** 2 * M)
        P["ZZ", j - 1] += s ** 2 * YY + 2 * r[j] * s ** 2 * MZ + (d[j] ** 2 + r[j] ** 2 * s ** 2) * M
        P["MX", j - 1] += d[j] * M
        P["MY", j - 1] += -s * (MZ + r[j] * M)
        P["MZ", j - 1] += c * (MZ + r[j] * M)
        P["M", j - 1] += M
    return {f"{k}{j}": sp.expand(v) for (k, j), v in P.items()}


def test_grouping_equals_khalils_rules_on_a_modified_dh_arm():
    robot = load_spec_text(KHALIL_ARM)
    B = robot.base_parameters(friction=False, rotor=False)
    assert B.exact
    n = robot.n
    sym = {k: robot.symbol(k) for k in ("d2", "r2", "d3", "r3", "d4", "r4", "d5", "r5", "r1")}
    alpha = {1: 0, 2: -sp.pi / 2, 3: sp.pi / 2, 4: -sp.pi / 2, 5: sp.pi / 2}
    d = {j: sym.get(f"d{j}", 0) for j in range(1, n + 1)}
    r = {j: sym[f"r{j}"] for j in range(1, n + 1)}
    rules = khalil_grouping(n, alpha, d, r, {str(x): x for x in par.symbols(robot)})
    mine = dict(B.combinations)
    for j in range(3, n + 1):
        # Khalil's general set for a revolute link: XXR, XY, XZ, YZ, ZZR, MXR, MYR (YY, MZ, M grouped)
        names = {nm for nm in mine if nm.rstrip("R")[-1] == str(j) and nm.rstrip("R")[:-1].isalpha()}
        assert {nm.rstrip("R")[:-1] for nm in names} == {"XX", "XY", "XZ", "YZ", "ZZ", "MX", "MY"}, names
        for nm in names:
            assert sp.expand(mine[nm] - rules[nm.rstrip("R")]) == 0, nm


def test_urdf_base_parameters_are_numbers_and_name_no_effect_parameters():
    robot, _ = arm("ur5")
    B = robot.base_parameters(friction=False, rotor=False)
    assert not B.exact and B.count == 36
    # joint 1 turns about the gravity axis: of link 1 only its inertia about that axis acts
    assert {f"{k}1" for k in ("M", "MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ")} <= set(B.no_effect)
    assert all(e.free_symbols <= set(par.symbols(robot)) for e in B.expressions)


def test_tree_with_mimic_base_regressor_times_base_parameters_is_tau():
    """A branching tree with a mimic joint (tests/test_trees.py): the structure runs over the parent
    array and the mimic rows fold as tau does; the rank is Pinocchio's on the projected regressor."""
    from test_trees import build
    robot, model, G, o = build([-1, 0, 1, 2, 1, 0, 5], seed=3, mimic={4: (1, 0.7, 0.1)})
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    check_base_regressor(robot)
    data = model.createData()
    rng = np.random.default_rng(SEED)
    rows = []
    for _ in range(200):
        q, qd, qdd = rng.uniform(-2, 2, (3, robot.n))
        rows.append(G.T @ pin.computeJointTorqueRegressor(model, data, G @ q + o, G @ qd, G @ qdd))
    W = np.vstack(rows)
    norms = np.linalg.norm(W, axis=0)
    W = W[:, norms > 1e-9 * norms.max()]
    s = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
    assert robot.base_parameters(friction=False, rotor=False).count == int(np.sum(s > 1e-9 * s[0]))
