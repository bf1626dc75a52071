"""Closed loops (symkin.constraints) on the built-in four-bar, against independent references.

* Pinocchio's constrained dynamics (``pin.constraintDynamics`` with a CONTACT_3D rigid constraint model
  between the rocker tip and the ground pivot, LOCAL_WORLD_ALIGNED, proximal mu = 1e-9 for its
  out-of-plane row) on a Pinocchio model built from the spec's constants (tests/pin_constraints.py):
  ``qdd`` and ``lambda`` to 1e-9 at seeded random assembled states and torques.
* Freudenstein's equation: the closed form and Newton's assembly agree to 1e-12 on both branches.
* Identities: ``Phi_q qdd = gamma`` to 1e-12 along an RK4 motion; the reduced model
  ``M_r qdd_i + h_r = tau_i`` equals the KKT solution; ``tau_actuated`` inverts it; the total energy of
  the unforced linkage drifts by less than 1e-7 J over 1 s of RK4 at dt = 1 ms (its energy is ~1 J).
"""
from __future__ import annotations

import numpy as np
import pytest

import symkin
from symkin.constraints import closed_form as cf

from helpers import one_error, run
from pin_constraints import constrained_dynamics, constraint_models, pinocchio_model

SEED = 20261224


@pytest.fixture(scope="module")
def fourbar():
    return symkin.load("fourbar")


def _dims(robot):
    v = {s.name: x for s, x in robot.parameters.items()}
    return v["a"], v["b"], v["c"], v["d"]


def _state(robot, rng):
    """An assembled configuration and a velocity along the constraints."""
    for _ in range(20):
        q1 = rng.uniform(-np.pi, np.pi)
        sols = cf.fourbar_joints(*_dims(robot), q1)
        if sols:
            q = sols[rng.integers(len(sols))]
            S = robot.numeric("null_space")(q)
            return q, (S @ rng.normal(size=S.shape[1])).ravel()
    raise AssertionError("no assembly found")


def test_qdd_and_lambda_equal_pinocchio(fourbar):
    rng = np.random.default_rng(SEED)
    model, frames = pinocchio_model(fourbar)
    cms = constraint_models(fourbar, model, frames)
    qdd, lam = fourbar.numeric("qdd"), fourbar.numeric("constraint_forces")
    for _ in range(5):
        q, v = _state(fourbar, rng)
        tau = rng.normal(size=3)
        ddq, lam_pin = constrained_dynamics(model, cms, q, v, tau, mu=1e-9)
        np.testing.assert_allclose(qdd(q, v, tau), ddq, rtol=0, atol=1e-9 * max(1, np.max(np.abs(ddq))))
        assert abs(lam_pin[2]) < 1e-9                    # the out-of-plane row, left out by axes: [x, y]
        np.testing.assert_allclose(lam(q, v, tau), lam_pin[:2], rtol=0, atol=1e-9 * max(1, np.max(np.abs(lam_pin))))


def test_freudenstein_equals_newton_on_both_branches(fourbar):
    rng = np.random.default_rng(SEED + 1)
    a, b, c, d = _dims(fourbar)
    for _ in range(10):
        q1 = rng.uniform(-np.pi, np.pi)
        for q in cf.fourbar_joints(a, b, c, d, q1):
            seed = q + rng.uniform(-0.1, 0.1, 3)
            got = symkin.assemble(fourbar, [q1], seed=seed, full=True)
            assert got.iterations <= 6
            np.testing.assert_allclose(np.angle(np.exp(1j * (got.q - q))), 0, atol=1e-12)
            theta4 = got.q.sum() - np.pi
            scale = 1 + sum(abs(k) for k in cf.freudenstein_constants(a, b, c, d))    # the size of its terms
            assert abs(cf.freudenstein_residual(a, b, c, d, q1, theta4)) < 1e-12 * scale


def _rk4(f, x, dt):
    k1 = f(x)
    k2 = f(x + dt / 2 * k1)
    k3 = f(x + dt / 2 * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_identities_along_an_rk4_motion(fourbar):
    rng = np.random.default_rng(SEED + 2)
    n = fourbar.n
    qdd, gamma, Phi = fourbar.numeric("qdd"), fourbar.numeric("constraint_bias"), fourbar.numeric("constraint_jacobian")
    K, P = fourbar.numeric("kinetic_energy"), fourbar.numeric("potential_energy")
    Mr, hr, S = fourbar.numeric("M_reduced"), fourbar.numeric("h_reduced"), fourbar.numeric("null_space")
    tau_a = fourbar.numeric("tau_actuated")
    q, v = _state(fourbar, rng)
    x = np.concatenate([q, v])
    zero = np.zeros(n)
    f = lambda x: np.concatenate([x[n:], qdd(x[:n], x[n:], zero)])
    E0 = K(q, v) + P(q)
    worst = 0.0
    for k in range(1000):
        x = _rk4(f, x, 1e-3)
        q, v = x[:n], x[n:]
        a = qdd(q, v, zero)
        worst = max(worst, float(np.max(np.abs(Phi(q) @ a - gamma(q, v)))))
        if k % 100 == 0:                                 # the reduced model is the KKT solution
            tau = np.array([rng.normal(), 0.0, 0.0])
            a = qdd(q, v, tau)
            ai = np.linalg.solve(Mr(q), tau[:1] - hr(q, v))
            np.testing.assert_allclose(ai, a[:1], atol=1e-10 * max(1, abs(a[0])))
            np.testing.assert_allclose(tau_a(q, v, a), tau[:1], atol=1e-9)
            np.testing.assert_allclose((S(q) @ v[:1]).ravel(), v, atol=1e-8)
    assert worst < 1e-12 * 1e2          # entries of ~1e2 rad/s^2: 1e-12 relative
    assert abs(K(q, v) + P(q) - E0) < 1e-7


def test_unreachable_assembly_is_an_error_with_the_residual(capsys):
    rc, out, err = run(capsys, "assemble", "fourbar", "--q", "0.3", "--seed", "0.3,1,2")
    assert rc == 0 and "0.544496" in out
    # a crank longer than the others cannot turn: the Grashof spec with d too long
    rc, out, err = run(capsys, "assemble", "fourbar", "--q", "0.3", "--param", "d=1.0")
    assert rc == 1 and "residual" in one_error(err)


CONSTRAINED = ["qdd", "constraint", "constraint_jacobian", "constraint_bias", "constraint_forces", "null_space",
               "M_reduced", "h_reduced", "tau_actuated"]


def test_exported_c_and_python_equal_the_casadi_functions(fourbar, tmp_path):
    """The export catalog carries the constrained functions: the generated module (through the built C
    library when a compiler is there, else NumPy) equals the CasADi functions to 1e-12."""
    import shutil

    from symkin.codegen.export import export
    from helpers import import_generated
    res = export(fourbar, tmp_path, targets=("c", "python"), functions=CONSTRAINED,
                 build=bool(shutil.which("cc") or shutil.which("gcc")) and bool(shutil.which("make")))
    mod = import_generated(tmp_path, "fourbar")
    rng = np.random.default_rng(SEED + 5)
    q, v = _state(fourbar, rng)
    tau, a = rng.normal(size=3), rng.normal(size=3)
    args = {("q",): (q,), ("q", "qd"): (q, v), ("q", "qd", "tau"): (q, v, tau), ("q", "qd", "qdd"): (q, v, a)}
    for name in CONSTRAINED:
        x = args[tuple(symkin.functions.QUANTITIES[name].inputs)]
        want = np.asarray(fourbar.numeric(name)(*x))
        got = np.asarray(getattr(mod, name)(*x))
        np.testing.assert_allclose(got.reshape(want.shape), want, rtol=0, atol=1e-12 * max(1, np.max(np.abs(want))))
    assert res.built or res.build_skipped


SPEC = """name: bar4
convention: dh
parameters: {d: 0.4}
joints:
  - {name: q1, a: 0.1, alpha: 0, d: 0, theta: 0}
  - {name: q2, a: 0.35, alpha: 0, d: 0, theta: 0}
  - {name: q3, a: 0.3, alpha: 0, d: 0, theta: 0}
constraints:
"""


@pytest.mark.parametrize("entry, words", [
    ("  - {name: loop, type: point, a: tool, b: world, b_offset: {xyz: [d, 0, 0]}}",
     ["over-constrained", "rank 2 of 3", "loop.z"]),
    ("  - {name: loop, type: point, a: tool, b: wrist, b_offset: {xyz: [d, 0, 0]}, axes: [x, y]}",
     ["constraints[0] (loop).b", "'wrist' is not a frame", "link1"]),
    ("  - {name: loop, type: point, a: tool, b: world, b_offset: {xyz: [d, 0, 0]}, axes: [x, y]}\n"
     "  - {name: again, type: point, a: tool, b: world, b_offset: {xyz: [d, 0, 0]}, axes: [y]}",
     ["over-constrained", "again.y"]),
    ("  - {name: loop, type: joint, a: q1, b: q9}", ["'q9' is not a joint"]),
    ("  - {name: loop, type: point, a: tool, axes: [w]}", ["'w' is not a row"]),
])
def test_bad_constraints_are_one_error_line(tmp_path, capsys, entry, words):
    path = tmp_path / "bar4.yaml"
    path.write_text(SPEC + entry + "\n")
    rc, out, err = run(capsys, "eval", str(path), "constraint", "--q", "0.1,0.2,0.3")
    one_error(err)
    assert rc == 2 and all(w in err for w in words), err


def test_actuated_and_ignore_constraints_on_the_command_line(capsys):
    rc, out, err = run(capsys, "eval", "fourbar", "qdd", "--q", "0.3,0.5,-2.2", "--qd", "0,0,0", "--tau", "0,0,0",
                       "--actuated", "q1,q2")
    assert rc == 2 and "1 degree of freedom" in one_error(err)
    rc, out, err = run(capsys, "eval", "fourbar", "null_space", "--q", "0.3,0.5,-2.2", "--actuated", "q2", "--json")
    assert rc == 0
    rc, out, err = run(capsys, "eval", "fourbar", "constraint", "--q", "0.3,0.5,-2.2", "--ignore-constraints")
    assert rc == 2 and "no constraints" in one_error(err)
    rc, out, err = run(capsys, "eval", "planar2r", "M", "--q", "0.3,0.5", "--contact", "nope")
    assert rc == 2 and "'nope' is not a frame" in one_error(err)


def test_statics_by_virtual_work_holds_the_linkage_still(fourbar):
    """tau_a = S^T J^T F (plus the gravity torque h_r(q, 0)) on the crank, the environment pushing back
    -F on the coupler's far end: the constrained forward dynamics gives qdd = 0 (1e-10)."""
    rng = np.random.default_rng(SEED + 6)
    q, _ = _state(fourbar, rng)
    zero = np.zeros(3)
    F = np.array([rng.normal(), rng.normal(), 0, 0, 0, rng.normal()])
    ta = fourbar.evaluate("statics_actuated", q, wrench=F, link="link2")
    J = fourbar.numeric("jacobian", link="link2")(q)
    tau = np.zeros(3)
    tau[0] = float(np.atleast_1d(ta)[0] + np.atleast_1d(fourbar.numeric("h_reduced")(q, zero))[0])
    np.testing.assert_allclose(fourbar.numeric("qdd")(q, zero, tau - J.T @ F), 0, atol=1e-10)


def test_derive_prints_the_closure_in_freudensteins_form_and_the_reduced_model(fourbar):
    from symkin.constraints.reduced import adjugate_null_space
    from symkin.report.derivation import Options, derive
    out = derive(fourbar, ["loops"], Options()).render("text")
    for text in ("K_1 cos θ_4 − K_2 cos θ_2 + K_3 = cos(θ_2 - θ_4)", "K_3 = (a² - b² + c² + d²)/(2 a c)",
                 "Δ = b c s_3", "Δ² M_r", "τ_a = Sᵀ Jᵀ F", "Φ_q ="):
        assert text in out, text
    # the printed S and M_r (the same memoised expressions) are the numeric ones
    det, N = adjugate_null_space(fourbar, numeric=False)
    rng = np.random.default_rng(SEED + 7)
    q, _ = _state(fourbar, rng)
    subs = dict(zip(fourbar.q, q)) | fourbar.parameter_values
    S = np.array(N.subs(subs).evalf(), dtype=float) / float(det.subs(subs))
    np.testing.assert_allclose(S, fourbar.numeric("null_space")(q), atol=1e-12)
    M = np.array(fourbar.mass_matrix(numeric=True).subs(subs).evalf(), dtype=float)
    np.testing.assert_allclose(S.T @ M @ S, fourbar.numeric("M_reduced")(q), atol=1e-12)
    Mr = np.array(fourbar.reduced_mass_matrix().subs(subs).evalf(), dtype=float)       # the SymPy method
    np.testing.assert_allclose(Mr, fourbar.numeric("M_reduced")(q), atol=1e-12)


def test_ignore_constraints_is_stated_in_derives_header(capsys):
    rc, out, err = run(capsys, "derive", "fourbar", "--fk", "--quiet", "--ignore-constraints")
    assert rc == 0 and "--ignore-constraints: the constraints loop are left out; this is the open tree" in out


def test_baumgarte_keeps_the_loop_closed(fourbar):
    """Without stabilisation phi drifts under explicit Euler; with alpha = beta = 50 /s it stays at least
    five times smaller (phi'' + 2 alpha phi' + beta^2 phi = 0 damps the integration error)."""
    rng = np.random.default_rng(SEED + 8)
    q0, v0 = _state(fourbar, rng)
    phi = fourbar.numeric("constraint")
    drift = {}
    for ab in ((0.0, 0.0), (50.0, 50.0)):
        f = fourbar.numeric("qdd", baumgarte=ab)
        q, v = q0.copy(), v0.copy()
        for _ in range(300):                   # explicit Euler, dt = 2 ms: a drifting integrator
            a = f(q, v, np.zeros(3))
            q, v = q + 2e-3 * v, v + 2e-3 * a
        drift[ab] = float(np.max(np.abs(phi(q))))
    assert drift[(0.0, 0.0)] > 1e-4
    assert drift[(50.0, 50.0)] < drift[(0.0, 0.0)] / 5
