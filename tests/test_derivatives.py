"""Derivatives of the dynamics (dtau_dq, dtau_dqd, dqdd_dq, dqdd_dqd, dqdd_dtau, Minv, rnea_derivatives,
aba_derivatives), both methods (analytical recursions and algorithmic differentiation), against:

* Pinocchio's ``computeRNEADerivatives``, ``computeABADerivatives`` and ``computeMinverse`` on the Panda, UR5
  and xArm7 URDFs of example-robot-data (Pinocchio's model built from the URDF truncated to symkin's chain,
  as in test_dynamics_pinocchio.py) and on random trees built through Pinocchio's API (test_trees.py), rigid
  bodies (Pinocchio has no friction), 1e-9 relative to max(1, |reference|) (doubles from the same constants;
  observed below 1e-12);
* central finite differences (step 1e-6) of symkin's own ``tau`` and ``qdd`` with friction on (viscous and
  Coulomb; |qd| > 0.2 keeps the Coulomb sign fixed), 1e-6 relative: the truncation error is ~1e-9 and the
  rounding error ~1e-10 for these magnitudes;
* identities: ``Minv M = I``, ``dqdd_dtau = Minv``, ``d qdd/dq = -Minv d tau/dq`` at the forward-dynamics
  ``qdd``, the single-output functions equal the multi-output ones.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

import robot_data
import symkin
from robot_data import ARMS
from symkin.io.urdf import load_urdf_text
from helpers import pinocchio_state  # noqa: E402

pin = pytest.importorskip("pinocchio")

SEED = 1111
METHODS = ("analytic", "ad")


def rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@functools.lru_cache(maxsize=None)
def arm(arm_id):
    _, rel_path, base, tip = next(a for a in ARMS if a[0] == arm_id)
    text = robot_data.urdf(rel_path).read_text()
    robot = load_urdf_text(text, origin=rel_path, base=base, tip=tip).without_friction()
    model = robot_data.reduced_pinocchio_model(text, base, robot.tips)    # the whole robot, locks as symkin's
    assert model.nv == robot.n
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    return robot, model


def symmetric(U):
    return np.triu(U) + np.triu(U, 1).T


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("arm_id", ["panda", "ur5", "xarm7"])
def test_derivatives_match_pinocchio(arm_id, method):
    robot, model = arm(arm_id)
    data = model.createData()
    n = robot.n
    rnead = robot.function("rnea_derivatives", method=method)
    abad = robot.function("aba_derivatives", method=method)
    minv = robot.function("Minv", method="aba" if method == "analytic" else "ldl")
    rng = np.random.default_rng(SEED)
    lo, hi = np.maximum(np.array(robot.lower), -np.pi), np.minimum(np.array(robot.upper), np.pi)
    for _ in range(3):
        q = rng.uniform(lo, hi)
        qd, qdd, tau = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-20, 20, n)
        qp, cols = pinocchio_state(robot, model, q)
        v, a, t = np.zeros(n), np.zeros(n), np.zeros(n)
        v[cols], a[cols], t[cols] = qd, qdd, tau
        sel = np.ix_(cols, cols)
        dq, dv, M = (np.asarray(x) for x in pin.computeRNEADerivatives(model, data, qp, v, a))
        ours = [np.asarray(x) for x in rnead(q, qd, qdd)]
        assert rel(ours[0], dq[sel]) < 1e-9
        assert rel(ours[1], dv[sel]) < 1e-9
        assert rel(ours[2], symmetric(M)[sel]) < 1e-9
        aq, av, Minv = (np.asarray(x) for x in pin.computeABADerivatives(model, data, qp, v, t))
        ours = [np.asarray(x) for x in abad(q, qd, tau)]
        assert rel(ours[0], aq[sel]) < 1e-9
        assert rel(ours[1], av[sel]) < 1e-9
        assert rel(ours[2], symmetric(Minv)[sel]) < 1e-9
        ref = symmetric(np.asarray(pin.computeMinverse(model, data, qp)))[sel]
        assert rel(minv(q), ref) < 1e-9


@pytest.mark.parametrize("name", ["branching", "star"])
def test_tree_derivatives_match_pinocchio(name):
    from test_trees import TREES, build
    robot, model, _, _ = build(TREES[name], seed=5, prismatic=(1,))
    data = model.createData()
    rng = np.random.default_rng(SEED)
    for method in METHODS:
        rnead = robot.function("rnea_derivatives", method=method)
        abad = robot.function("aba_derivatives", method=method)
        q, v, a = (rng.uniform(-1.5, 1.5, robot.n) for _ in range(3))
        ref = pin.computeRNEADerivatives(model, data, q, v, a)
        for ours, theirs in zip(rnead(q, v, a), ref[:2] + (symmetric(np.asarray(ref[2])),)):
            assert rel(ours, theirs) < 1e-9
        ref = pin.computeABADerivatives(model, data, q, v, a)
        for ours, theirs in zip(abad(q, v, a), ref[:2] + (symmetric(np.asarray(ref[2])),)):
            assert rel(ours, theirs) < 1e-9
        assert rel(robot.function("Minv", method="aba")(q), symmetric(np.asarray(pin.computeMinverse(model, data, q)))) < 1e-9


def central(f, x, eps=1e-6):
    cols = []
    for k in range(len(x)):
        e = np.zeros(len(x))
        e[k] = eps
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * eps))
    return np.column_stack(cols)


def friction_tree():
    """A random tree (a prismatic joint, two branches) with viscous, asymmetric Coulomb and offset friction."""
    import sympy as sp
    from test_trees import build
    robot, _, _, _ = build([-1, 0, 1, 0, 3], seed=4, prismatic=(3,))
    for k, j in enumerate(robot.joints):
        j.viscous, j.coulomb, j.friction_offset = sp.Float(0.1 + 0.05 * k), sp.Float(0.3), sp.Float(0.02 * k)
        j.coulomb_negative = sp.Float(0.2) if k % 2 else None
    return robot


@pytest.mark.parametrize("name", ["puma560", "panda", "tree"])
def test_derivatives_with_friction_match_finite_differences(name):
    robot = friction_tree() if name == "tree" else robot_data.load(name)
    assert robot.has_friction
    n = robot.n
    tau, qdd = robot.numeric("tau"), robot.numeric("qdd")
    rng = np.random.default_rng(SEED)
    for method in METHODS:
        for _ in range(2):
            q = rng.uniform(-1, 1, n)
            qd = rng.choice([-1, 1], n) * rng.uniform(0.2, 1.5, n)       # away from qd = 0 (Coulomb)
            a, t = rng.uniform(-1, 1, n), rng.uniform(-5, 5, n)
            assert rel(robot.function("dtau_dq", method=method)(q, qd, a), central(lambda x: tau(x, qd, a), q)) < 1e-6
            assert rel(robot.function("dtau_dqd", method=method)(q, qd, a), central(lambda x: tau(q, x, a), qd)) < 1e-6
            assert rel(robot.function("dqdd_dq", method=method)(q, qd, t), central(lambda x: qdd(x, qd, t), q)) < 1e-6
            assert rel(robot.function("dqdd_dqd", method=method)(q, qd, t), central(lambda x: qdd(q, x, t), qd)) < 1e-6
        assert rel(robot.function("dqdd_dtau")(q), central(lambda x: qdd(q, qd, x), t)) < 1e-6


def test_coulomb_friction_adds_nothing_and_viscous_adds_its_diagonal():
    robot = robot_data.load("puma560")
    rigid = robot.without_friction()
    rng = np.random.default_rng(SEED)
    q, qd, a = (rng.uniform(-1, 1, robot.n) for _ in range(3))
    dv = np.asarray(robot.function("dtau_dqd")(q, qd, a)) - np.asarray(rigid.function("dtau_dqd")(q, qd, a))
    viscous = np.array([float(j.viscous) for j in robot.coordinates])
    assert np.any(viscous) and np.any([float(j.coulomb) for j in robot.coordinates])
    assert np.allclose(dv, np.diag(viscous), atol=1e-12)
    assert np.allclose(np.asarray(robot.function("dtau_dq")(q, qd, a)), np.asarray(rigid.function("dtau_dq")(q, qd, a)),
                       atol=1e-12)


@pytest.mark.parametrize("name", ["planar2r", "puma560", "ur5", "panda"])
def test_identities_and_methods_agree(name):
    robot = robot_data.load(name)
    n = robot.n
    rng = np.random.default_rng(SEED)
    q, qd, a, t = (rng.uniform(-1, 1, n) for _ in range(4))
    M = np.asarray(robot.function("M")(q))
    outs = {}
    for method in METHODS:
        outs[method] = [np.asarray(x) for x in robot.function("rnea_derivatives", method=method)(q, qd, a)]
        outs[method] += [np.asarray(x) for x in robot.function("aba_derivatives", method=method)(q, qd, t)]
    for x, y in zip(outs["analytic"], outs["ad"]):
        assert rel(x, y) < 1e-10
    dq, dv, M2 = (np.asarray(x) for x in robot.function("rnea_derivatives")(q, qd, a))
    aq, av, Minv = (np.asarray(x) for x in robot.function("aba_derivatives")(q, qd, t))
    assert rel(M2, M) < 1e-12
    for method in ("aba", "ldl"):
        assert np.abs(np.asarray(robot.function("Minv", method=method)(q)) @ M - np.eye(n)).max() < 1e-10
    assert rel(robot.function("dqdd_dtau")(q), Minv) < 1e-12
    # d qdd / d q = -M^-1 d tau / d q at the forward-dynamics acceleration
    qdd = np.asarray(robot.numeric("qdd")(q, qd, t))
    assert rel(aq, -Minv @ np.asarray(robot.function("dtau_dq")(q, qd, qdd))) < 1e-10
    assert rel(av, -Minv @ np.asarray(robot.function("dtau_dqd")(q, qd, qdd))) < 1e-10
    assert rel(robot.function("dtau_dq")(q, qd, a), dq) < 1e-12
    assert rel(robot.function("dqdd_dqd")(q, qd, t), av) < 1e-12


def test_the_export_keeps_the_method_with_fewer_instructions():
    robot = robot_data.load("ur5")
    for name in ("rnea_derivatives", "dtau_dq", "aba_derivatives"):
        counts = [robot.function(name, method=m).n_instructions() for m in METHODS]
        assert robot.function(name).n_instructions() == min(counts)
    assert robot.function("Minv").n_instructions() == min(robot.function("Minv", method=m).n_instructions()
                                                          for m in ("aba", "ldl"))


def test_mimic_robot_derivatives_are_the_projected_ones():
    from test_trees import build
    mimic = {2: (1, -0.5, 0.1)}
    robot, _, _, _ = build([-1, 0, 1, 2], seed=9, mimic=mimic)
    n = robot.n
    rng = np.random.default_rng(SEED)
    q, qd, a, t = (rng.uniform(-1, 1, n) for _ in range(4))
    tau, qdd = robot.numeric("tau"), robot.numeric("qdd")
    for method in METHODS:
        d = robot.function("rnea_derivatives", method=method)(q, qd, a)
        assert rel(d[0], central(lambda x: tau(x, qd, a), q)) < 1e-6
        assert rel(d[1], central(lambda x: tau(q, x, a), qd)) < 1e-6
        e = robot.function("aba_derivatives", method=method)(q, qd, t)
        assert rel(e[0], central(lambda x: qdd(x, qd, t), q)) < 1e-6
        assert rel(e[2], central(lambda x: qdd(q, qd, x), t)) < 1e-6
    with pytest.raises(ValueError):
        robot.function("Minv", method="sideways")


def test_symbolic_derivatives_equal_the_casadi_functions():
    import sympy as sp
    robot = symkin.load("planar2r")
    dq, dv, M = robot.inverse_dynamics_derivatives(numeric=True)
    Minv = robot.inverse_mass_matrix(numeric=True)
    rng = np.random.default_rng(SEED)
    q, qd, a = (rng.uniform(-1, 1, 2) for _ in range(3))
    subs = dict(zip(list(robot.q) + list(robot.qd) + list(robot.qdd), list(q) + list(qd) + list(a)))
    num = [np.array(sp.N(X.subs(subs)), dtype=float) for X in (dq, dv, M, Minv)]
    ref = [np.asarray(x) for x in robot.function("rnea_derivatives")(q, qd, a)] + [np.asarray(robot.function("Minv")(q))]
    for x, y in zip(num, ref):
        assert rel(x, y) < 1e-12


def test_eval_prints_the_derivatives(capsys):
    import json
    from symkin.cli import main
    assert main(["eval", "planar2r", "dtau_dq", "--q", "0.1,0.2", "--qd", "0.3,0.4", "--qdd", "0.5,0.6", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = robot_data.load("planar2r").function("dtau_dq")([0.1, 0.2], [0.3, 0.4], [0.5, 0.6])
    assert out["quantity"] == "dtau_dq" and np.allclose(out["value"], np.asarray(ref), atol=1e-14)
    assert main(["eval", "planar2r", "Minv", "--q", "0.1,0.2", "--json"]) == 0
    assert np.shape(json.loads(capsys.readouterr().out)["value"]) == (2, 2)
    assert main(["eval", "planar2r", "dqdd_dq", "--q", "0.1,0.2", "--qd", "0,0"]) == 2
    assert "needs --tau" in capsys.readouterr().err


def test_free_parameters_are_the_last_input(tmp_path):
    from pathlib import Path
    text = (Path(symkin.__file__).parent / "robots" / "planar2r.yaml").read_text()
    path = tmp_path / "p2.yaml"
    path.write_text("\n".join("  m1: null" if line.startswith("  m1:") else line for line in text.splitlines()))
    robot = symkin.load(str(path))
    fixed = robot.with_parameters({"m1": 1.5})
    args = ([0.1, 0.2], [0.3, -0.4], [1.0, 2.0])
    for name in ("rnea_derivatives", "aba_derivatives", "Minv", "dtau_dqd"):
        f, g = robot.function(name), fixed.function(name)
        assert f.name_in()[-1] == "p"
        outs_f, outs_g = f(*args[:g.n_in()], [1.5]), g(*args[:g.n_in()])
        for a, b in zip(outs_f if isinstance(outs_f, tuple) else [outs_f], outs_g if isinstance(outs_g, tuple) else [outs_g]):
            assert rel(a, b) < 1e-13


def test_pairing_split_by_rows_adds_up_to_the_whole():
    """pair(rows=...) (the backward pass's pairings of some bodies only, what bench/bench_rnea_pairing.py leaves
    to a C loop): the pairings of the free-flyer's six bodies and those of the 1-DoF joints' bodies are disjoint
    and add up to rnea_derivatives' matrices, at seeded states (1e-12); and every subtree is a contiguous range."""
    import casadi as ca
    from symkin.dynamics.derivative_builders import _mat, _split, terms
    from symkin.dynamics.derivatives import pair, rnea_passes, subtree_lists
    robot = symkin.load("planar2r", floating_base=True)
    T = terms(robot)
    tree = T.tree
    assert all(s == list(range(i, i + len(s))) for i, s in enumerate(subtree_lists(tree)))
    P = rnea_passes(tree, T.F.q, T.F.qd, _split(T.s.qdd, T.n), world=T.world)
    one = [i for i, b in enumerate(tree.bodies) if b.multi is None]
    assert one == [6, 7]
    parts = [pair(tree, P, rows=rows) for rows in (one, range(6))]
    _, args = T.s.inputs("q", "qd", "qdd")
    f = ca.Function("f", args, [_mat(x) for x in pair(tree, P)] + [_mat(x) for p in parts for x in p])
    rng = np.random.default_rng(25)
    for _ in range(5):
        q = robot.random_configuration(rng)
        qd, qdd = rng.uniform(-1, 1, (2, robot.n))
        out = [np.asarray(x) for x in f(q, qd, qdd)]
        whole, a, b = out[:3], out[3:6], out[6:]
        for w, x, y in zip(whole, a, b):
            assert np.all((x == 0) | (y == 0))                       # no entry paired twice
            assert np.abs(x).max() > 0 and np.abs(y).max() > 0
            np.testing.assert_allclose(x + y, w, rtol=0, atol=1e-12 * (1 + np.abs(w).max()))
