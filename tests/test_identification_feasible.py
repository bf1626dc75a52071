"""``identify --out`` always writes a model that loads (issue: specs with friction -1e-8 that symkin refused).

Simulated experiments: the built-in robot's own inverse dynamics (``tau``) plus, with friction on, a
known viscous and Coulomb friction ``fv qd + fc sign(qd)`` added to the torques, plus Gaussian noise
of 0, 0.01 or 0.5 N m; an excitation of random (fixed-seed) Fourier coefficients, 2 harmonics over
4 s at 50 Hz. Through the command line (``identify ROBOT DATA.csv --method M --out FILE --json``):

* ``physical`` always writes; ``ls``/``wls`` either write or refuse with one ``error:`` line that names
  the non-physical estimates and points at ``--method physical`` (nothing written);
* every written file loads with ``symkin.load`` and its ``tau`` predicts the noiseless torques of a
  *held-out* trajectory (other random coefficients) within 3x the noise (noise 0: 1e-6 of the torque
  RMS), friction included;
* the report marks the parameters at a bound and lists what the projection moved (after >= 0 for the
  drive values; |after - before| = moved);
* regression: the frictionless UR5, six noise seeds, ``ls`` and ``physical`` (the issue's case), and
  ``symkin eval FILE tau`` on the written file.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

import symkin
from symkin.cli import main
from symkin.identification import data as dt
from symkin.identification import estimation as est
from symkin.identification import excitation as ex
from symkin.identification import feasible
from symkin.io import identified as output
from symkin.identification import parameters as par
from run_once import run_folder  # noqa: E402
from shared_solves import shared  # noqa: E402

PERIOD, RATE, K = 4.0, 50.0, 2
_ROBOTS, _TRAJ = {}, {}


@pytest.fixture(scope="module", autouse=True)
def _shared_physical_solves(tmp_path_factory):
    """``ls --out`` and ``physical`` on the same simulated log solve the same IPOPT problem first: solved
    once per run (tests/shared_solves.py: the same inputs bit for bit give the same answer)."""
    folder = run_folder(tmp_path_factory) / "physical-solves"
    folder.mkdir(exist_ok=True)
    with shared(folder):
        yield


def robot(name):
    if name not in _ROBOTS:
        r = symkin.load(name)
        _ROBOTS[name] = (r, r.numeric("tau"))
    return _ROBOTS[name]


def trajectory(name, seed):
    """``(t, q, qd, qdd)``: seed 0 an optimised excitation (few iterations), else random feasible Fourier
    coefficients (held out)."""
    key = (name, seed)
    if key not in _TRAJ and seed == 0:
        r, _ = robot(name)
        _TRAJ[key] = ex.excite(r, harmonics=K, period=PERIOD, rate=RATE, seed=1, starts=1, samples=30,
                               max_iter=40).sample(RATE)
    if key not in _TRAJ:
        r, _ = robot(name)
        lo, hi, vmax, amax = ex.limits(r)
        X = ex._start(np.random.default_rng(seed), r.n, K, PERIOD, lo, hi, vmax, amax).reshape(r.n, 2 * K + 1).T
        _TRAJ[key] = ex.Excitation(X * np.r_[1.0, np.full(2 * K, 2.0)][:, None], PERIOD, K).sample(RATE)
    return _TRAJ[key]


def truth(name, friction, q, qd, qdd):
    r, tau = robot(name)
    T = np.array([np.asarray(tau(*x), float).ravel() for x in zip(q, qd, qdd)])
    if friction:
        rng = np.random.default_rng(42)
        T = T + rng.uniform(0.5, 2.0, r.n) * qd + rng.uniform(0.2, 1.0, r.n) * np.sign(qd)
    return T


def experiment(tmp_path, name, friction, noise, seed=0):
    t, q, qd, qdd = trajectory(name, 0)
    T = truth(name, friction, q, qd, qdd) + np.random.default_rng(seed).normal(size=q.shape) * noise
    path = tmp_path / f"{name}_{int(friction)}_{noise}_{seed}.csv"
    dt.write_csv(path, t, {"q": q, "qd": qd, "qdd": qdd, "tau": T})
    return path


def identify(capsys, name, data, method, out, cli=True):
    """``identify NAME DATA --method M --out OUT --json``: ``(exit code, stdout, stderr)``; ``cli=False``
    the same steps in-process on the cached robot (its base parameters are built once)."""
    if cli:
        code = main(["identify", name, str(data), "--method", method, "--out", str(out), "--json"])
        captured = capsys.readouterr()
        return code, captured.out, captured.err
    r, _ = robot(name)
    fit = est.identify(r, dt.read_csv(data, r.n), method, standard=True)
    if fit.nonphysical:
        return 2, "", f"error: {feasible.refusal(fit)}\n"
    output.write_model(r, fit.standard, out, "test")
    return 0, json.dumps(fit.as_dict()), ""


def check_written_or_refused(capsys, tmp_path, name, friction, noise, method, seed=0, cli=False, predict=True):
    data = experiment(tmp_path, name, friction, noise, seed)
    out = tmp_path / f"id_{method}_{seed}.yaml"
    code, stdout, err = identify(capsys, name, data, method, out, cli)
    if code == 2:
        assert method != "physical", err
        assert err.startswith("error: --out: the ") and err.count("\n") == 1, err
        assert "not physically consistent" in err and "--method physical" in err and " = " in err, err
        assert not out.exists()
        return None
    assert code == 0, err
    rep = json.loads(stdout)
    loaded = symkin.load(str(out))               # the point of the issue: it always loads
    assert loaded.n == robot(name)[0].n
    if not predict:
        return rep
    # held out: another trajectory, the noiseless truth
    t, q, qd, qdd = trajectory(name, 7)
    want = truth(name, friction, q, qd, qdd)
    tau = loaded.numeric("tau")
    got = np.array([np.asarray(tau(*x), float).ravel() for x in zip(q, qd, qdd)])
    rms = np.sqrt(np.mean((got - want) ** 2, axis=0))
    tol = 3 * noise if noise else 1e-6 * np.sqrt(np.mean(want ** 2))
    assert np.all(rms <= tol), (rms, tol)
    # the report: the projection's moves and the parameters at a bound
    std = {p["name"]: p for p in rep["standard_parameters"]}
    for m in rep["projection"]:
        assert abs(abs(m["after"] - m["before"]) - m["moved"]) <= 1e-15 * max(1.0, abs(m["before"]))
        assert std[m["name"]]["projected_from"] == m["before"] and std[m["name"]]["value"] == m["after"]
    r, _ = robot(name)
    for c in feasible.drive_bounded(r):
        p = std[par.layout(r).names[c]]
        assert p["value"] >= 0
        assert p["at_bound"] == (p["value"] <= feasible.AT_BOUND * feasible.tolerance_scale(r)[c])
    assert all({"at_bound", "beyond_bound"} <= set(p) for p in rep["base_parameters"])
    return rep


CASES = ([("planar2r", f, s, m) for f in (False, True) for s in (0.0, 0.01, 0.5) for m in ("ls", "wls", "physical")]
         + [("ur5", f, s, m) for f, s, m in [(False, 0.0, "ls"), (True, 0.01, "physical"), (True, 0.5, "wls")]]
         + [("panda", True, 0.01, "physical")])


@pytest.mark.parametrize("name,friction,noise,method", CASES)
def test_every_written_model_loads_and_predicts_held_out_torques(capsys, tmp_path, name, friction, noise, method):
    cli = name == "planar2r" and noise == 0.01 and not friction      # the command line itself, three times
    rep = check_written_or_refused(capsys, tmp_path, name, friction, noise, method, cli=cli)
    if noise == 0 or method == "physical":
        assert rep is not None                   # exact data has physical estimates; physical always writes


@pytest.mark.parametrize("method", ["ls", "physical"])
def test_frictionless_ur5_six_noise_seeds(capsys, tmp_path, method):
    written = 0
    for seed in range(6):
        rep = check_written_or_refused(capsys, tmp_path, "ur5", False, 0.01, method, seed, cli=seed == 0,
                                       predict=seed < 2)
        written += rep is not None
        if rep is not None and seed == 0:
            path = tmp_path / f"id_{method}_0.yaml"
            assert main(["eval", str(path), "tau", "--q", "0.1,0.2,0.3,0.4,0.5,0.6", "--qd", "1,1,1,1,1,1",
                         "--qdd", "0,0,0,0,0,0", "--json"]) == 0
            assert len(json.loads(capsys.readouterr().out)["value"]) == 6
    assert written == 6 or method == "ls"


#: the former solver's objective on these six logs (IPOPT on J = L L^T after 465-1,000 iterations, after
#: the projection onto the feasible set): the convex problem's minimum can only be lower
IPOPT_OBJECTIVE = (6.604272, 13.386000, 7.413369, 5.348749, 23.908275, 10.429990)


def test_the_physical_fit_is_no_worse_than_the_former_solver_on_the_ur5(tmp_path, monkeypatch):
    """The documented objective, computed here from the solver's inputs: ``|Rs (K pi - theta)|^2`` plus
    ``1e-3 b / P`` times the squared distance to the robot's own parameters in their typical sizes,
    at the written (projected) standard parameters."""
    r, _ = robot("ur5")
    seen = []
    solve = est.physical

    def spy(robot_, B, Rs, theta, *args, **kw):
        out = solve(robot_, B, Rs, theta, *args, **kw)
        seen.append((B, Rs, np.asarray(theta, float), kw.get("exact", False)))
        return out
    monkeypatch.setattr(est, "physical", spy)
    pi0, s = par.numeric_values(r), feasible.typical(r)
    for seed, former in enumerate(IPOPT_OBJECTIVE):
        seen.clear()
        fit = est.identify(r, dt.read_csv(experiment(tmp_path, "ur5", False, 0.01, seed), r.n), "physical")
        (B, Rs, theta, exact), = seen
        assert not exact
        e = Rs @ (B.K_numeric @ fit.standard - theta)
        f = float(e @ e) + 1e-3 * B.count * float(np.sum(((fit.standard - pi0) / s) ** 2)) / len(pi0)
        assert f <= former, (seed, f, former)
        assert fit.iterations < 300, fit.iterations          # about 100 Newton steps (IPOPT: 1,000)


def test_a_fit_stopped_short_says_so(tmp_path, monkeypatch):
    """``identify --method physical`` warns (the CLI prints one ``warning:`` line) when the barrier method
    ends before its duality gap is reached; its answer is still strictly physical."""
    import warnings
    from symkin.identification import consistent
    r, _ = robot("planar2r")
    # noise seeds no other test uses: the module shares solves of identical inputs (shared_solves)
    short, full = (dt.read_csv(experiment(tmp_path, "planar2r", True, 0.01, seed), r.n) for seed in (11, 12))
    monkeypatch.setattr(consistent, "MAX_STEPS", 4)
    with pytest.warns(RuntimeWarning, match="stopped after 4 Newton steps"):
        fit = est.identify(r, short, "physical")
    assert fit.iterations == 4 and fit.standard is not None
    monkeypatch.setattr(consistent, "MAX_STEPS", 500)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert est.identify(r, full, "physical").iterations < 500


def test_projection_moves_values_onto_the_feasible_set():
    """Independent of the solver: a vector with friction -8.6e-9 and a body with a negative pseudo-inertia
    eigenvalue comes back with friction 0 and every eigenvalue at least MARGIN tr(J); the moves are listed."""
    r, _ = robot("planar2r")
    lay = par.layout(r)
    pi = par.numeric_values(r).copy()
    fv = lay.index("fv_1")
    pi[fv] = -8.6e-9
    cols = list(lay.body[1])
    J = par.pseudo_inertia(pi[cols])
    w, V = np.linalg.eigh(J)
    w[0] = -1e-6
    pi[cols] = par.from_pseudo_inertia((V * w) @ V.T)
    assert feasible.violations(r, pi)             # beyond round-off: named
    out, moves = feasible.project(r, pi)
    assert out[fv] == 0 and {m.name for m in moves} >= {"fv_1"}
    Jp = par.pseudo_inertia(out[cols])
    assert np.linalg.eigvalsh(Jp)[0] >= 0.99 * feasible.MARGIN * np.trace(Jp)
    assert feasible.violations(r, out) == []
    m, _, Ic = par.to_inertial(out[cols])
    assert m > 0 and np.linalg.eigvalsh(Ic)[0] > 0


def test_text_report_marks_bounds_and_moves(capsys, tmp_path):
    data = experiment(tmp_path, "planar2r", False, 0.0)
    code = main(["identify", "planar2r", str(data), "--method", "physical", "--out", str(tmp_path / "p.yaml")])
    out = capsys.readouterr().out
    assert code == 0
    assert "at bound 0" in out and "standard parameters at a bound" in out and "fv_1" in out


def _dual_matrix(g10):
    """``Z`` (symmetric 4x4) with ``tr(Z A_k) = g10[k]`` for the unit pseudo-inertias ``A_k``: the 10 x 10
    linear system in Z's upper triangle (numpy only)."""
    A = [par.pseudo_inertia(np.eye(10)[k]) for k in range(10)]
    pairs = [(i, j) for i in range(4) for j in range(i, 4)]
    L = np.array([[Ak[i, j] * (1 if i == j else 2) for i, j in pairs] for Ak in A])
    Z = np.zeros((4, 4))
    for (i, j), v in zip(pairs, np.linalg.solve(L, g10)):
        Z[i, j] = Z[j, i] = v
    return Z


def _exact_solves(monkeypatch):
    """Spy on the exact fit of ``settle``: its inputs ``(bodies, bounded, A, c, scale)`` and its result (every solve
    run, none answered by the module's shared solves)."""
    from symkin.identification import consistent
    monkeypatch.setattr(est, "physical", getattr(est.physical, "__wrapped__", est.physical))
    seen, solve = [], consistent.minimise_exact

    def spy(bodies, bounded, A, c, scale, *args):
        res = solve(bodies, bounded, A, c, scale, *args)
        seen.append((np.asarray(bodies), np.asarray(bounded, int), np.asarray(A), np.asarray(c), np.asarray(scale), res))
        return res
    monkeypatch.setattr(consistent, "minimise_exact", spy)
    return seen


def test_ls_refusal_is_proved_by_a_certificate_and_names_the_bodies_it_rests_on(tmp_path, monkeypatch):
    """The frictionless UR5 at 0.01 N m (seed 0): ``ls --out`` refuses. Checked with numpy, not with the
    solver: (1) the multiplier ``w`` of ``A x = c`` (``K pi = theta`` in the free values) that phase I
    returns is a Farkas certificate that no physical model has these base parameters: ``A^T w`` is
    ``tr(Z_b A_k)`` on each body with ``Z_b`` positive semidefinite, ``>= 0`` on the bounded drive values
    (those ``K pi = theta`` does not fix), 0 elsewhere, and ``w c < 0``; (2) the exact model of least violation meets ``A x = c``; (3) the refusal
    says "no physical model has ..." and names exactly the bodies that carry at least 1% of the
    certificate."""
    r, _ = robot("ur5")
    seen = _exact_solves(monkeypatch)
    fit = est.identify(r, dt.read_csv(experiment(tmp_path, "ur5", False, 0.01, 0), r.n), "ls", standard=True)
    assert fit.standard is None and fit.nonphysical
    (bodies, bounded, A, c, scale, res), = seen
    assert not res.feasible and res.margin < 0 and res.w is not None
    # (1) the certificate: A^T w = (tr(Z_b A_k))_k on each body, Z_b >= 0; >= 0 on the drive values; else 0
    g = A.T @ res.w
    Z = [_dual_matrix(g[b]) for b in bodies]
    big = max(np.abs(np.linalg.eigvalsh(Zb)).max() for Zb in Z)
    assert all(np.linalg.eigvalsh(Zb)[0] >= -1e-6 * big for Zb in Z)          # tolerances: 1e-6 of the largest
    assert np.all(g[res.bounded] >= -1e-6 * big)         # the bounded values K pi = theta leaves free
    other = np.setdiff1d(np.arange(len(g)), np.r_[bodies.ravel(), res.bounded])
    assert np.all(np.abs(g[other]) <= 1e-6 * big)
    assert res.w @ c < -1e-5 * np.linalg.norm(res.w) * np.linalg.norm(c)     # ten times beyond them
    assert np.abs(A @ res.x - c).max() <= 1e-9 * np.abs(c).max()
    items = [item for item in fit.nonphysical if item.startswith("no physical model has ")]
    assert len(items) == 1 and " (they conflict with bod" in items[0], fit.nonphysical
    named = items[0].rsplit(" (they conflict with ", 1)[1].rstrip(")").split(" and ")[0].split(" ", 1)[1].split(", ")
    # (3) the bodies named are those that carry at least 1% of the certificate, tr(Z_b T_b) with
    # T_b = diag(i, i, i, m) (the body's typical sizes), of the total with the drive values'
    T = [np.diag([(b[4] + b[7] + b[9]) / 6.0] * 3 + [b[0]]) for b in scale[bodies]]
    share = np.r_[[np.trace(Zb @ Tb) for Zb, Tb in zip(Z, T)], g[res.bounded] * scale[res.bounded]]
    share = share / share.sum()
    assert named == [j.name for k, j in enumerate(r.joints) if share[k] >= 0.01], (named, share)


def test_a_refusal_names_no_body_when_an_exact_physical_model_exists(tmp_path, monkeypatch):
    """planar2r, no friction, 0.5 N m: once the drive values below 0 are named (and set to 0), a strictly
    physical model with exactly the other base parameters exists -- checked with numpy on the exact fit's
    point: ``A x = c``, every pseudo-inertia's eigenvalues and the bounded drive values above 0 -- so the
    refusal names no body (the former IPOPT fit named q2 (ls) and q1, q2 (wls): it had not converged)."""
    r, _ = robot("planar2r")
    seen = _exact_solves(monkeypatch)
    data = dt.read_csv(experiment(tmp_path, "planar2r", False, 0.5), r.n)
    for method in ("ls", "wls"):
        seen.clear()
        fit = est.identify(r, data, method, standard=True)
        assert fit.nonphysical and not any(item.startswith("no physical model") for item in fit.nonphysical)
        (bodies, bounded, A, c, _, res), = seen
        assert res.feasible and res.margin > 0
        assert np.abs(A @ res.x - c).max() <= 1e-9 * np.abs(c).max()
        assert all(np.linalg.eigvalsh(par.pseudo_inertia(res.x[b]))[0] > 0 for b in bodies)
        fixed = np.setdiff1d(bounded, res.bounded)         # values K pi = theta fixes (at 0 or above)
        assert np.all(res.x[res.bounded] > 0) and np.all(res.x[fixed] >= 0)
