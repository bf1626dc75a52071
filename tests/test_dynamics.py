"""Dynamics against textbook closed forms, identities of Lagrangian mechanics, and each other.

* The single link driven through a gear (Spong, Hutchinson & Vidyasagar, section 6.1):
  ``(r^2 Jm + J_L) qdd + B qd + M g l sin q = u``, ``B = r B_m + B_L``, exactly (SymPy).
* The planar 2R arm (Spong Example 7.3.3 / eq. 7.84-7.88): M, C, g exactly.
* On seeded random states of every built-in robot and a few example-robot-data arms:
  M symmetric positive definite, ``Mdot - 2C`` skew (``Mdot`` by differentiating the CasADi ``M``),
  energy balance ``dE/dt = qd^T tau`` without friction, and the Lagrangian SX functions equal the
  recursive ones to 1e-10 (relative to max(1, |value|); both are exact, differences are round-off
  of ~1e-15 times the size of intermediate terms).
* ``symkin eval`` bad input: one ``error:`` line, exit 2.
"""
from __future__ import annotations

import json
import textwrap

import casadi as ca
import numpy as np
import pytest
import sympy as sp

import symkin
from symkin.cli import main
from symkin.io import builtin_names

import robot_data
from robot_data import ARMS, urdf

SEED = 31337
TOL = 1e-10

SINGLE_LINK = """\
name: geared_link
convention: dh
parameters: {r: null, Jm: null, JL: null, Bm: null, BL: null, mL: null, l: null, g0: null}
gravity: [g0, 0, 0]          # "down" is +x: q = 0 hangs down, P = -mL g0 l cos q
joints:
  - name: q
    type: revolute
    a: 0
    alpha: 0
    d: 0
    theta: 0
    link: {mass: mL, com: [l, 0, 0], inertia: [0, 0, JL - mL*l**2, 0, 0, 0]}   # J_L about the joint
    motor: {inertia: Jm, gear_ratio: r}
    friction: {viscous: r*Bm + BL}
"""


@pytest.fixture(scope="module")
def single_link(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "geared_link.yaml"
    path.write_text(SINGLE_LINK)
    return symkin.load(str(path))


@pytest.mark.parametrize("method", ["rnea", "lagrange"])
def test_single_link_with_geared_motor(single_link, method):
    r = single_link
    S = {str(s): s for s in r.parameters}
    q, qd, qdd = r.q[0], r.qd[0], r.qdd[0]
    B = S["r"] * S["Bm"] + S["BL"]
    expected = (S["r"] ** 2 * S["Jm"] + S["JL"]) * qdd + B * qd + S["mL"] * S["g0"] * S["l"] * sp.sin(q)
    tau = r.inverse_dynamics(method=method)
    assert tau.shape == (1, 1)
    assert sp.simplify(tau[0] - expected) == 0
    assert sp.simplify(r.mass_matrix(method=method)[0, 0] - (S["r"] ** 2 * S["Jm"] + S["JL"])) == 0
    assert sp.simplify(r.gravity_vector(method=method)[0] - S["mL"] * S["g0"] * S["l"] * sp.sin(q)) == 0
    assert r.coriolis_matrix(method=method)[0, 0] == 0


def test_single_link_parameters_are_inputs(single_link):
    """Symbolic parameters become the last input p, in spec order, of every dynamics function."""
    r = single_link
    f = r.function("tau")
    assert f.name_in() == ["q", "qd", "qdd", "p"]
    names = [str(s) for s in r.free_parameters]
    vals = dict(r=50.0, Jm=2e-4, JL=0.3, Bm=1e-3, BL=0.05, mL=1.5, l=0.4, g0=9.81)
    p = [vals[k] for k in names]
    q, qd, qdd = 0.7, -0.3, 1.1
    expected = (vals["r"] ** 2 * vals["Jm"] + vals["JL"]) * qdd + (vals["r"] * vals["Bm"] + vals["BL"]) * qd \
        + vals["mL"] * vals["g0"] * vals["l"] * np.sin(q)
    assert float(f(q, qd, qdd, p)) == pytest.approx(expected, rel=1e-12)
    assert float(r.function("qdd")(q, qd, expected, p)) == pytest.approx(qdd, rel=1e-12)
    numeric = r.with_parameters(vals)
    assert float(numeric.function("tau")(q, qd, qdd)) == pytest.approx(expected, rel=1e-12)


def trig_zero(expr, qs) -> bool:
    """Exact zero test of a polynomial in sin/cos of the joint angles: expand, then reduce modulo
    ``s_i^2 + c_i^2 - 1`` (a Groebner basis already); faster than ``simplify`` on raw Lagrangians."""
    expr = sp.expand(sp.expand_trig(sp.sympify(expr)))
    if expr == 0:
        return True
    s = sp.symbols(f"s0:{len(qs)}")
    c = sp.symbols(f"c0:{len(qs)}")
    expr = expr.subs({sp.sin(q): s[i] for i, q in enumerate(qs)}).subs({sp.cos(q): c[i] for i, q in enumerate(qs)})
    gens = [x for pair in zip(s, c) for x in pair]
    basis = [s[i] ** 2 + c[i] ** 2 - 1 for i in range(len(qs))]
    return sp.reduced(sp.expand(expr), basis, *gens)[1] == 0


def all_zero(m, qs):
    return all(trig_zero(e, qs) for e in sp.Matrix(m))


@pytest.mark.parametrize("method", ["rnea", "lagrange"])
def test_planar2r_spong_closed_forms(method):
    r = symkin.load("planar2r")
    P = {str(s): s for s in r.parameters}
    a1, lc1, lc2, m1, m2, I1, I2 = (P[k] for k in ("a1", "lc1", "lc2", "m1", "m2", "I1", "I2"))
    q1, q2 = r.q
    q1d, q2d = r.qd
    g0 = sp.Float(9.81)      # the spec's gravity is [0, -9.81, 0]
    c2 = sp.cos(q2)
    M = sp.Matrix([[m1 * lc1 ** 2 + m2 * (a1 ** 2 + lc2 ** 2 + 2 * a1 * lc2 * c2) + I1 + I2,
                    m2 * (lc2 ** 2 + a1 * lc2 * c2) + I2],
                   [m2 * (lc2 ** 2 + a1 * lc2 * c2) + I2, m2 * lc2 ** 2 + I2]])
    h = -m2 * a1 * lc2 * sp.sin(q2)
    C = sp.Matrix([[h * q2d, h * q2d + h * q1d], [-h * q1d, 0]])
    g = sp.Matrix([(m1 * lc1 + m2 * a1) * g0 * sp.cos(q1) + m2 * lc2 * g0 * sp.cos(q1 + q2),
                   m2 * lc2 * g0 * sp.cos(q1 + q2)])
    qs = list(r.q)
    assert all_zero(r.mass_matrix(method=method) - M, qs)
    assert all_zero(r.coriolis_matrix(method=method) - C, qs)
    assert all_zero(r.gravity_vector(method=method) - g, qs)
    c = r.christoffel_symbols(method=method)
    # Spong (7.87): c_121 = c_211 = c_221 = h, c_112 = -h, others 0 (our index order c[i][j][k])
    expected = {(0, 0, 1): h, (0, 1, 0): h, (0, 1, 1): h, (1, 0, 0): -h}
    for i in range(2):
        for j in range(2):
            for k in range(2):
                assert trig_zero(c[i][j][k] - expected.get((i, j, k), 0), qs)
    # the energies: K = qd^T M qd / 2 and P with dP/dq = g
    assert trig_zero(r.kinetic_energy(method=method) - (r.qd.T * M * r.qd)[0] / 2, qs)
    assert all_zero(sp.Matrix([r.potential_energy()]).jacobian(r.q).T - g, qs)


def test_symbolic_matches_casadi_and_forward_dynamics_inverts():
    r = symkin.load("planar2r")
    rng = np.random.default_rng(SEED)
    q, qd, qdd = (rng.uniform(-2, 2, 2) for _ in range(3))
    subs = {**dict(zip(r.q, q)), **dict(zip(r.qd, qd)), **dict(zip(r.qdd, qdd))}
    tau_sym = np.array(r.inverse_dynamics(numeric=True).subs(subs), dtype=float).ravel()
    tau_fun = np.array(r.function("tau")(q, qd, qdd)).ravel()
    np.testing.assert_allclose(tau_sym, tau_fun, rtol=1e-12, atol=1e-12)
    at_tau = {**subs, **dict(zip(r.tau_symbols, tau_fun))}
    for method in ("rnea", "lagrange", "aba"):
        qdd_sym = r.forward_dynamics(numeric=True, method=method).subs(at_tau)
        np.testing.assert_allclose(np.array(qdd_sym, dtype=float).ravel(), qdd, rtol=1e-10, atol=1e-10)


def test_friction_model_sign_and_motor_inertia():
    """puma560 has viscous and Coulomb friction and motor inertia: tau - tau_rigid = B qd + Fc sign(qd)."""
    r = robot_data.load("puma560")
    rng = np.random.default_rng(SEED)
    q, qd, qdd = (rng.uniform(-1, 1, r.n) for _ in range(3))
    fric = np.array(r.function("tau")(q, qd, qdd) - r.function("tau", friction=False)(q, qd, qdd)).ravel()
    B = np.array([float(j.viscous) for j in r.joints])
    # Corke's asymmetric Coulomb friction: the positive side for qd > 0, the negative one for qd < 0
    Fc = np.where(qd > 0, [float(j.coulomb) for j in r.joints], [-float(j.coulomb_negative) for j in r.joints])
    np.testing.assert_allclose(fric, B * qd + Fc, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.array(r.function("friction")(qd)).ravel(), B * qd + Fc, rtol=1e-12)
    # the rotor inertia r^2 Jm sits on the diagonal of M: compare with the robot without motors
    bare = symkin.load("puma560")
    for j in bare.joints:
        j.motor_inertia = sp.Integer(0)
    arm = np.array([float(j.gear_ratio ** 2 * j.motor_inertia) for j in r.joints])
    assert np.all(arm > 0)
    np.testing.assert_allclose(np.array(r.function("M")(q) - bare.function("M")(q)), np.diag(arm),
                               rtol=1e-12, atol=1e-12)
    # qdd inverts tau with friction on and off
    for friction in (True, False):
        tau = r.function("tau", friction=friction)(q, qd, qdd)
        np.testing.assert_allclose(np.array(r.function("qdd", friction=friction)(q, qd, tau)).ravel(), qdd,
                                   rtol=1e-9, atol=1e-9)


# --------------------------------------------------------------------------- properties on random states

ARM_SAMPLE = tuple(a[0] for a in ARMS)          # every example-robot-data arm

# a PoE arm with what the DH built-ins lack: tilted revolute axes off the origin, a tilted
# prismatic axis, a screw joint, full inertia tensors, a geared motor with friction
SCREWY = """\
name: screwy
convention: poe
home: {xyz: [0.3, 0.2, 0.9], rpy: [0.1, 0.2, 0.3]}
joints:
  - {name: t1, type: revolute, axis: [0, 0, 1], point: [0, 0, 0],
     link: {mass: 2.0, com: [0.1, 0.05, 0.2], inertia: [0.02, 0.03, 0.01, 0.001, 0.002, 0.0005]}}
  - {name: t2, type: revolute, axis: [2/3, 2/3, 1/3], point: [0.1, 0, 0.4],
     link: {mass: 1.5, com: [0.2, 0.1, 0.45], inertia: [0.01, 0.02, 0.015, 0.0, 0.001, 0.0]},
     motor: {inertia: 0.0001, gear_ratio: 30}, friction: {viscous: 0.2, coulomb: 0.5}}
  - {name: d3, type: prismatic, axis: [0.6, 0.8, 0],
     link: {mass: 1.0, com: [0.25, 0.3, 0.6], inertia: [0.005, 0.006, 0.007, 0.0001, 0.0, 0.0002]}}
  - {name: h4, type: screw, axis: [0, 1, 0], point: [0.3, 0.2, 0.8], pitch: 0.05,
     link: {mass: 0.5, com: [0.3, 0.25, 0.85], inertia: [0.001, 0.002, 0.0015, 0, 0, 0]}}
"""


def _load(name, tmp_dir=None):
    if name in builtin_names():
        return robot_data.load(name)            # shared by the session: these tests only read the robot
    if name == "screwy_poe":
        path = tmp_dir / "screwy.yaml"
        path.write_text(SCREWY)
        return symkin.load(str(path))
    _, path, base, tip = next(a for a in ARMS if f"{a[0]}_urdf" == name)
    if base is None:
        return robot_data.load(path, tip)
    return symkin.load(str(urdf(path)), base=base, tip=tip)


ROBOTS = sorted(builtin_names()) + [f"{a}_urdf" for a in ARM_SAMPLE] + ["screwy_poe"]


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    cache = {}
    tmp_dir = tmp_path_factory.mktemp("robots")

    def get(name):
        if name not in cache:
            cache[name] = _load(name, tmp_dir)
        return cache[name]
    return get


def _states(n, k=4):
    rng = np.random.default_rng(SEED + n)
    return [tuple(rng.uniform(-1.5, 1.5, n) for _ in range(3)) for _ in range(k)]


def _rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.mark.parametrize("name", ROBOTS)
def test_mass_matrix_spd_and_skew_property(loaded, name):
    r = loaded(name)
    n = r.n
    fM, fC = r.function("M"), r.function("C")
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    Mq = fM(q)
    Mdot = ca.reshape(ca.jacobian(ca.vec(Mq), q) @ qd, n, n)
    N = ca.Function("N", [q, qd], [Mdot - 2 * fC(q, qd)])
    for qv, qdv, _ in _states(n):
        M = np.array(fM(qv))
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * max(1, np.abs(M).max()))
        assert np.linalg.eigvalsh(M).min() > 0
        S = np.array(N(qv, qdv))
        assert np.abs(S + S.T).max() <= TOL * max(1.0, np.abs(S).max())
        # C qd is the velocity part of the inverse dynamics
        cqd = np.array(fC(qv, qdv) @ qdv).ravel()
        rig = np.array(r.function("tau", friction=False)(qv, qdv, np.zeros(n)) - r.function("g")(qv)).ravel()
        assert _rel(cqd, rig) <= TOL


@pytest.mark.parametrize("name", ROBOTS)
def test_energy_balance(loaded, name):
    """Along the frictionless motion qdd = FD(q, qd, tau): d/dt (K + P) = qd^T tau (for a closed
    mechanism, of its open tree: the constrained balance at assembled states is in test_constraints)."""
    r = loaded(name)
    if getattr(r, "constraints", None):
        r = r.open_tree()
    n = r.n
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    E = r.function("kinetic_energy")(q, qd) + r.function("potential_energy")(q)
    dE = ca.jacobian(E, q) @ qd + ca.jacobian(E, qd) @ qdd
    f_dE = ca.Function("dE", [q, qd, qdd], [dE])
    fdd = r.function("qdd", friction=False)
    for qv, qdv, tau in _states(n):
        acc = fdd(qv, qdv, tau)
        power = float(qdv @ tau)
        assert float(f_dE(qv, qdv, acc)) == pytest.approx(power, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_lagrange_and_recursive_agree(loaded, name):
    r = loaded(name)
    n = r.n
    for qv, qdv, qddv in _states(n, k=2):
        args = {"M": (qv,), "C": (qv, qdv), "g": (qv,), "tau": (qv, qdv, qddv), "qdd": (qv, qdv, qddv)}
        for quantity, a in args.items():
            fast = r.function(quantity)(*a)
            slow = r.function(quantity, method="lagrange")(*a)
            assert _rel(fast, slow) <= TOL, quantity
        for friction in (True, False):
            aba = r.function("qdd", method="aba", friction=friction)(qv, qdv, qddv)
            assert _rel(aba, r.function("qdd", friction=friction)(qv, qdv, qddv)) <= TOL


def test_method_aba_is_for_qdd_only():
    r = symkin.load("planar2r")
    with pytest.raises(ValueError, match="aba"):
        r.function("M", method="aba")
    with pytest.raises(ValueError, match="unknown dynamics method"):
        r.function("tau", method="kane")


def test_recursive_functions_are_small_and_sparse():
    """The recursive SX functions stay far below the Lagrangian ones (guards against a regression
    to dense algebra; the benchmark reports the actual counts)."""
    r = robot_data.load("ur5")
    for quantity in ("M", "C", "tau", "qdd"):
        fast = r.function(quantity).n_instructions()
        slow = r.function(quantity, method="lagrange").n_instructions()
        assert fast < slow, quantity


def test_symbolic_recursive_and_lagrange_agree_scara():
    r = symkin.load("scara")
    for what in ("mass_matrix", "coriolis_matrix", "gravity_vector"):
        a = getattr(r, what)(method="rnea")
        b = getattr(r, what)(method="lagrange")
        assert all_zero(a - b, list(r.q)), what


# --------------------------------------------------------------------------- CLI


def _err(capsys):
    out, err = capsys.readouterr()
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    return lines[0]


def test_cli_values(capsys):
    assert main(["eval", "planar2r", "M", "--q", "0.3,-0.4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    r = robot_data.load("planar2r")
    np.testing.assert_allclose(out["value"], np.array(r.function("M")([0.3, -0.4])), rtol=1e-12)
    assert main(["eval", "puma560", "tau", "--q", "0,0,0,0,0,0", "--qd", "1,1,1,1,1,1",
                 "--qdd", "0,0,0,0,0,0", "--no-friction", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    r = robot_data.load("puma560")
    ref = np.array(r.function("tau", friction=False)(np.zeros(6), np.ones(6), np.zeros(6))).ravel()
    np.testing.assert_allclose(out["value"], ref, rtol=1e-12)


def test_cli_C_needs_qd(capsys):
    assert main(["eval", "planar2r", "C", "--q", "0,0"]) == 2
    assert "--qd" in _err(capsys)


@pytest.mark.parametrize("argv, word", [
    (["eval", "planar2r", "M", "--q", "0,0,0"], "--q"),
    (["eval", "planar2r", "tau", "--q", "0,0", "--qd", "0", "--qdd", "0,0"], "--qd"),
    (["eval", "planar2r", "qdd", "--q", "0,0", "--qd", "0,0", "--tau", "1,2,3"], "--tau"),
])
def test_cli_wrong_lengths(capsys, argv, word):
    assert main(argv) == 2
    assert word in _err(capsys)


def test_cli_symbolic_mass_needs_param(capsys, tmp_path):
    spec = tmp_path / "arm.yaml"
    spec.write_text(textwrap.dedent("""\
        name: arm
        convention: dh
        parameters: {m2: null}
        joints:
          - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0,
             link: {mass: 1, com: [-0.5, 0, 0], inertia: [0, 0, 0.1, 0, 0, 0]}}
          - {name: q2, type: revolute, a: 1, alpha: 0, d: 0, theta: 0,
             link: {mass: m2, com: [-0.5, 0, 0], inertia: [0, 0, 0.1, 0, 0, 0]}}
        """))
    assert main(["eval", str(spec), "M", "--q", "0,0"]) == 2
    assert "m2" in _err(capsys)
    assert main(["eval", str(spec), "M", "--q", "0,0", "--param", "m2=2", "--json"]) == 0
    value = np.array(json.loads(capsys.readouterr().out)["value"])
    # both links along x at q = 0: M_22 = I2 + m2 lc2^2 = 0.1 + 2 * 0.25
    assert value[1, 1] == pytest.approx(0.1 + 2 * 0.25, rel=1e-12)


def test_trig_zero_helper_can_fail():
    q1, q2 = sp.symbols("q1 q2")
    assert trig_zero(sp.sin(q1) ** 2 + sp.cos(q1) ** 2 - 1, [q1, q2])
    assert trig_zero(sp.cos(q1 + q2) - sp.cos(q1) * sp.cos(q2) + sp.sin(q1) * sp.sin(q2), [q1, q2])
    assert not trig_zero(sp.sin(q1) ** 2, [q1, q2])
    assert not trig_zero(sp.cos(q1 + q2) - sp.cos(q1) * sp.cos(q2), [q1, q2])


@pytest.mark.parametrize("name", ["puma560", "screwy_poe"])
def test_recursive_algorithms_on_floats_match_the_sx_functions(loaded, name):
    """The recursive algorithms run unchanged on the NumPy engine (the 'double' twin of the SX code)."""
    from symkin import kinematics as kin
    from symkin.dynamics import friction
    from symkin.dynamics import recursive as rb
    from symkin.engines import NUMPY
    r = loaded(name)
    tree = rb.compile_tree(kin.compile_chain(r, NUMPY))
    arm = np.array([float(a) for a in friction.reflected_inertia(tree.chain)])
    for q, qd, qdd in _states(r.n, k=2):
        ql, qdl = list(q), list(qd)
        M = np.array(rb.crba(tree, ql), dtype=float) + np.diag(arm)
        assert _rel(M, r.function("M")(q)) <= 1e-12
        C = np.array(rb.coriolis_matrix(tree, ql, qdl), dtype=float)
        assert _rel(C, r.function("C")(q, qd)) <= 1e-12
        tau = np.array(rb.rnea(tree, ql, qdl, list(qdd)), dtype=float).ravel() + arm * qdd
        assert _rel(tau, np.array(r.function("tau", friction=False)(q, qd, qdd)).ravel()) <= 1e-12
        bias = np.array(rb.rnea(tree, ql, qdl), dtype=float).ravel()
        x = np.array(rb.ldl_solve(M.tolist(), list(tau - bias)), dtype=float)
        assert _rel(x, qdd) <= 1e-9


def test_simplify_option_gives_the_closed_form():
    """``simplify=True`` (expand + trigsimp where cheap) prints planar 2R's C as Spong does."""
    r = symkin.load("planar2r")
    P = {str(s): s for s in r.parameters}
    h = -P["m2"] * P["a1"] * P["lc2"] * sp.sin(r.q[1])
    q1d, q2d = r.qd
    C = r.coriolis_matrix(simplify=True)
    assert sp.expand(C - sp.Matrix([[h * q2d, h * (q1d + q2d)], [-h * q1d, 0]])) == sp.zeros(2, 2)
    assert sp.count_ops(C) <= sp.count_ops(r.coriolis_matrix())
