"""Closed-form IK from the joint axes (symkin.ik_all, symkin.ik(method="analytic"), symkin ik --all).

For each arm, seeded random configurations within the limits (a continuous joint in [-pi, pi])
give targets T = fk(q). Checked:
* every returned solution's FK (symkin's, and Pinocchio's on the real URDF files) equals T
  to 1e-9 entrywise (the solver accepts 1e-10 after polishing; 1e-9 leaves room for the
  independent FK's rounding);
* the generating q is among the solutions modulo 2 pi (1e-7 per joint: the closed form is exact
  up to rounding, polished where the geometry is only nearly structured);
* no two solutions are the same (modulo 2 pi, 1e-6), at most 8;
* ``within_limits`` is the robot's limits applied to each solution;
* a numeric census: solutions that the numeric solver (Levenberg--Marquardt from 200 random
  seeds, converged to 1e-10 on the pose) finds are all in the closed-form set (1e-6 per joint).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import robot_data
import symkin
from symkin import cli
from symkin.inverse_kinematics.closed_form import NoClosedFormError, analyze

N_RANDOM = 2000

# id, robot (built-in or URDF path), tip, the joint given, the family the geometry gives
ARMS = [
    ("puma560", "puma560", None, None, "spherical wrist"),
    ("ur5", "ur5", None, None, "three parallel axes"),
    ("ur5_urdf", "ur_description/urdf/ur5_robot.urdf", "tool0", None, "three parallel axes"),
    ("ur10_urdf", "ur_description/urdf/ur10_robot.urdf", "tool0", None, "three parallel axes"),
    ("kinova_j2s6s200", "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", None, "spherical wrist"),
    ("stanford", "stanford", None, None, "spherical wrist"),
    ("panda_q7", "panda", None, "q7", "spherical wrist (inverted chain)"),
    ("panda_urdf_q7", "panda_description/urdf/panda.urdf", "panda_link8", "panda_joint7",
     "spherical wrist (inverted chain)"),
]
IDS = [a[0] for a in ARMS]


def load(source, tip):
    return robot_data.load(source, tip)


def box(robot):
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    return np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)


def configurations(robot, count, seed):
    lo, hi = box(robot)
    return np.random.default_rng(seed).uniform(lo, hi, (count, robot.n))


def revolute(robot):
    return np.array([j.type.value != "prismatic" for j in robot.joints])


def joint_distance(a, b, rev):
    """Max over joints of |a - b|, revolute angles modulo 2 pi."""
    d = np.asarray(a, float) - np.asarray(b, float)
    d = np.where(rev, np.remainder(d + np.pi, 2 * np.pi) - np.pi, d)
    return float(np.max(np.abs(d)))


def joint_distances(A, B, rev):
    """:func:`joint_distance` of every row of ``A`` (k, n) to every row of ``B`` (m, n): (k, m)."""
    d = np.asarray(A, float)[:, None, :] - np.asarray(B, float)[None, :, :]
    d = np.where(rev, np.remainder(d + np.pi, 2 * np.pi) - np.pi, d)
    return np.max(np.abs(d), axis=2)


def given(robot, free, q):
    return {free: float(q[robot.joint_names.index(free)])} if free else None


@pytest.mark.parametrize("arm, source, tip, free, family", ARMS, ids=IDS)
def test_random_targets(arm, source, tip, free, family):
    robot = load(source, tip)
    rev = revolute(robot)
    fk = robot.numeric("fk")
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    counts = {}
    for q in configurations(robot, N_RANDOM, seed=IDS.index(arm) + 1):
        T = np.array(fk(q))
        res = symkin.ik_all(robot, T, free=given(robot, free, q))
        assert res.family == family
        assert 1 <= res.count <= 8
        counts[res.count] = counts.get(res.count, 0) + 1
        S = res.solutions
        # every solution's FK (one batched call: each row evaluated as fk(s) alone)
        assert np.abs(np.asarray(fk(S)).reshape(-1, 4, 4) - T).max() < 1e-9
        assert joint_distances(S, q[None, :], rev).min() < 1e-7, (q, res.solutions)
        D = joint_distances(S, S, rev)
        assert np.all(D[np.tril_indices(res.count, -1)] > 1e-6)
        inside = np.all((S >= lo - 1e-12) & (S <= hi + 1e-12), axis=1).tolist()
        assert inside == res.within_limits
        # revolute angles in (-pi, pi], unless only another turn of the angle is within the limits
        for k, i in zip(*np.nonzero(rev & ~((-np.pi < S) & (S <= np.pi)))):
            x, a, b = S[k, i], lo[i], hi[i]
            w = math.remainder(x, 2 * np.pi)
            assert a - 1e-12 <= x <= b + 1e-12 and not (a <= w <= b)
    # a 6R arm of these families has up to 8 solutions, and generic targets have several
    assert max(counts) == 8 if "panda" not in arm else max(counts) in (4, 8)


@pytest.mark.parametrize("arm, source, tip, free, family", [a for a in ARMS if a[1].endswith(".urdf")],
                         ids=[a[0] for a in ARMS if a[1].endswith(".urdf")])
def test_solutions_match_pinocchio(arm, source, tip, free, family):
    """The FK of every solution by Pinocchio on the real file (independent of symkin's FK)."""
    pin = pytest.importorskip("pinocchio")
    robot = load(source, tip)
    text = robot_data.urdf(source).read_text(encoding="utf-8")
    model = robot_data.reduced_pinocchio_model(text, None, robot.tips)
    data = model.createData()
    fid = model.getFrameId(robot.tip_link)

    def pin_fk(q):
        qp = pin.neutral(model)
        for i, j in enumerate(robot.joints):
            jm = model.joints[model.getJointId(j.name)]
            if jm.nq == 2:      # a continuous joint: (cos, sin)
                qp[jm.idx_q:jm.idx_q + 2] = [np.cos(q[i]), np.sin(q[i])]
            else:
                qp[jm.idx_q] = q[i]
        pin.framesForwardKinematics(model, data, qp)
        return data.oMf[fid].homogeneous

    for q in configurations(robot, 50, seed=101):
        T = pin_fk(q)
        res = symkin.ik_all(robot, T, free=given(robot, free, q))
        assert res.count >= 1
        for s in res.solutions:
            assert np.abs(pin_fk(s) - T).max() < 1e-9


def dls_with_joint_held(robot, T, k, seeds, iterations=40):
    """Damped least squares over every joint but ``k`` (held at its seed value) from all ``seeds``
    at once (CasADi's map of fk and the body Jacobian), within the limits: the numeric census of an
    arm with a joint given (symkin.ik has no held joints). Returns the seeds' results that
    converged (pose error below 1e-11), as rows."""
    N, n = seeds.shape
    fk = robot.function("fk").map(N)
    jb = robot.function("jacobian", frame="body").map(N)
    lo, hi = box(robot)
    cols = [i for i in range(n) if i != k]
    X = seeds.copy()
    Rt, pt = T[:3, :3], T[:3, 3]
    for _ in range(iterations):
        Tq = np.array(fk(X.T)).reshape(4, N, 4).transpose(1, 0, 2)
        R, p = Tq[:, :3, :3], Tq[:, :3, 3]
        D = np.einsum("kji,jl->kil", R, Rt)                         # R^T R_t
        e = np.concatenate([np.einsum("kji,kj->ki", R, pt - p),     # first-order body error [v; w]
                            0.5 * np.stack([D[:, 2, 1] - D[:, 1, 2], D[:, 0, 2] - D[:, 2, 0],
                                            D[:, 1, 0] - D[:, 0, 1]], axis=1)], axis=1)
        J = np.array(jb(X.T)).reshape(6, N, n).transpose(1, 0, 2)[:, :, cols]
        H = np.einsum("kji,kjl->kil", J, J) + 1e-9 * np.eye(len(cols))
        dq = np.linalg.solve(H, np.einsum("kji,kj->ki", J, e)[..., None])[..., 0]
        X[:, cols] = np.clip(X[:, cols] + dq, lo[cols], hi[cols])
    ok = np.linalg.norm(e, axis=1) < 1e-11
    return X[ok]


@pytest.mark.parametrize("arm, source, tip, free, family", ARMS, ids=IDS)
def test_numeric_census(arm, source, tip, free, family):
    """Every solution a numeric solver finds from 200 random seeds is in the closed-form set."""
    robot = load(source, tip)
    rev = revolute(robot)
    fk = robot.numeric("fk")
    n_numeric = n_closed = 0
    for t, q in enumerate(configurations(robot, 3, seed=200 + IDS.index(arm))):
        T = np.array(fk(q))
        closed = symkin.ik_all(robot, T, free=given(robot, free, q))
        seeds = configurations(robot, 200, seed=300 + 7 * t)
        if free:
            k = robot.joint_names.index(free)
            seeds[:, k] = q[k]
            found = list(dls_with_joint_held(robot, T, k, seeds))
        else:
            found = []
            for seed, q0 in enumerate(seeds):
                res = symkin.ik(robot, T, q0=q0, method="lm", max_attempts=1, backend="casadi", seed=seed,
                                tolerance=1e-10)
                if res.success:
                    found.append(res.q)
        assert found, "the numeric solver found nothing"
        distinct = []
        for x in found:
            assert min(joint_distance(x, s, rev) for s in closed.solutions) < 1e-6, (x, closed.solutions)
            if all(joint_distance(x, y, rev) > 1e-6 for y in distinct):
                distinct.append(x)
        assert len(distinct) <= sum(closed.within_limits)
        n_numeric += len(distinct)
        n_closed += sum(closed.within_limits)
    assert n_numeric >= 0.75 * n_closed        # the census sees most of the solutions within the limits


def test_panda_with_a_middle_joint_given():
    """q4 given: the axes after it move with it (computed per call); the shoulder (1-3) still meets."""
    robot = robot_data.load("panda")
    rev = revolute(robot)
    fk = robot.numeric("fk")
    for q in configurations(robot, 100, seed=7):
        T = np.array(fk(q))
        res = symkin.ik_all(robot, T, free={"q4": q[3]})
        assert min(joint_distance(s, q, rev) for s in res.solutions) < 1e-7
        assert all(np.abs(np.array(fk(s)) - T).max() < 1e-9 and abs(s[3] - q[3]) < 1e-15 for s in res.solutions)


@pytest.mark.parametrize("name, counts", [("planar2r", 1), ("planar3r", 2), ("scara", 2)])
def test_planar_arms_and_scara(name, counts):
    robot = robot_data.load(name)
    rev = revolute(robot)
    fk = robot.numeric("fk")
    assert analyze(robot).plan.family == "planar"
    for q in configurations(robot, 200, seed=11):
        T = np.array(fk(q))
        res = symkin.ik_all(robot, T)
        assert res.count == counts
        assert min(joint_distance(s, q, rev) for s in res.solutions) < 1e-9
        for s in res.solutions:
            assert np.abs(np.array(fk(s)) - T).max() < 1e-9
    if name == "planar2r":       # both elbows reach the point; only one has the tool's angle
        q = np.array([0.4, -1.0])
        res = symkin.ik_all(robot, np.array(fk(q)), position_only=True)
        assert res.count == 2 and np.allclose(sorted(s[1] for s in res.solutions), [-1.0, 1.0])


def test_symkin_ik_analytic_picks_the_solution_nearest_the_seed():
    robot = robot_data.load("puma560")
    fk = robot.numeric("fk")
    q = np.array([0.3, 0.4, -0.8, 0.5, 0.9, -0.2])
    T = np.array(fk(q))
    allsol = symkin.ik_all(robot, T)
    for s in allsol.solutions:
        if not np.all((s >= robot.lower) & (s <= robot.upper)):
            continue
        res = symkin.ik(robot, T, q0=s + 0.01, method="analytic")
        assert isinstance(res, symkin.inverse_kinematics.IKResult)
        assert res.success and np.allclose(res.q, s, atol=1e-12) and res.method == "analytic"
        assert len(res.solutions) == allsol.count and res.position_error < 1e-12
    # the same type as the numeric methods: its q seeds them
    res2 = symkin.ik(robot, T, q0=res.q, method="lm")
    assert res2.success and np.allclose(res2.q, res.q, atol=1e-6)


def test_singular_targets_return_the_representative_and_say_so():
    robot = robot_data.load("puma560")
    fk = robot.numeric("fk")
    # the wrist singularity q5 = 0: only q4 + q6 is determined
    q = np.array([0.2, 0.5, -0.7, 0.6, 0.0, 0.3])
    res = symkin.ik_all(robot, np.array(fk(q)))
    rep = [i for i, s in enumerate(res.solutions) if abs(s[4]) < 1e-9 and abs(s[0] - 0.2) < 1e-9
           and abs(s[2] + 0.7) < 1e-9]
    assert len(rep) == 1
    s = res.solutions[rep[0]]
    assert abs(s[3]) < 1e-12 and abs(s[5] - 0.9) < 1e-9           # q4 = 0 and q6 = (q4 + q6) of the target
    assert any("q4 is arbitrary" in n for n in res.notes[rep[0]])
    assert res.count == 7                   # the two q5 branches of this elbow/shoulder meet at q5 = 0
    # the UR5 elbow stretched (q3 = 0): its two branches meet
    ur5 = robot_data.load("ur5")
    q = np.array([0.3, -0.8, 0.0, 0.4, 1.1, -0.5])
    res = symkin.ik_all(ur5, np.array(ur5.numeric("fk")(q)))
    mine = [i for i, s in enumerate(res.solutions) if joint_distance(s, q, revolute(ur5)) < 1e-7]
    assert len(mine) == 1 and "q3: its two branches meet (a singular configuration)" in res.notes[mine[0]]
    assert res.count < 8
    for s in res.solutions:
        assert np.abs(np.array(ur5.numeric("fk")(s)) - np.array(ur5.numeric("fk")(q))).max() < 1e-9


# ---------------------------------------------------------------------------- no closed form, bad input


OFFSET_WRIST = """name: offset_wrist
convention: dh
joints:
  - {name: q1, type: revolute, a: 0, alpha: pi/2, d: 0.4, theta: 0}
  - {name: q2, type: revolute, a: 0.5, alpha: 0, d: 0, theta: 0}
  - {name: q3, type: revolute, a: 0.05, alpha: pi/2, d: 0, theta: 0}
  - {name: q4, type: revolute, a: 0, alpha: -pi/2, d: 0.45, theta: 0}
  - {name: q5, type: revolute, a: 0.03, alpha: pi/2, d: 0, theta: 0}
  - {name: q6, type: revolute, a: 0, alpha: 0, d: 0.1, theta: 0}
"""


def test_no_closed_form_is_a_clear_error(tmp_path, capsys):
    spec = tmp_path / "offset_wrist.yaml"
    spec.write_text(OFFSET_WRIST)
    robot = symkin.load(str(spec))
    T = np.array(robot.numeric("fk")(np.zeros(6)))
    with pytest.raises(NoClosedFormError) as err:
        symkin.ik_all(robot, T)
    msg = str(err.value)
    assert isinstance(err.value, symkin.SpecError) and "\n" not in msg
    assert "no closed-form IK for offset_wrist" in msg and "method='auto'" in msg
    assert "the axes of q4, q5, q6 do not meet in one point (q5 and q6 are 0.03 m apart)" in msg
    assert "the axes of q2, q3, q4 are not parallel" in msg
    with pytest.raises(NoClosedFormError):
        symkin.ik(robot, T, method="analytic")
    assert cli.main(["ik", str(spec), "--target-q", "0,0,0,0,0,0", "--all", "--json"]) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.count("\n") == 1 and out.err.startswith("error: no closed-form IK")
    # a 7-DoF arm needs a joint given
    xarm = symkin.load(str(robot_data.urdf("xarm_description/urdf/xarm7.urdf")))
    with pytest.raises(NoClosedFormError, match=r"7 joints to solve .* free=\{NAME: VALUE\}"):
        symkin.ik_all(xarm, np.array(xarm.numeric("fk")(np.zeros(7))))


def test_bad_input():
    robot = robot_data.load("ur5")
    T = np.array(robot.numeric("fk")(np.full(6, 0.3)))
    bad = T.copy()
    bad[0, 0] += 0.01
    with pytest.raises(ValueError, match="not a rigid transform"):
        symkin.ik_all(robot, bad)
    bad = T.copy()
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        symkin.ik_all(robot, bad)
    with pytest.raises(ValueError, match="4x4"):
        symkin.ik_all(robot, np.eye(3))
    with pytest.raises(symkin.SpecError, match="no joint 'q9'"):
        symkin.ik_all(robot_data.load("panda"), np.eye(4), free={"q9": 0.0})
    with pytest.raises(symkin.SpecError, match="finite"):
        symkin.ik_all(robot_data.load("panda"), np.eye(4), free={"q7": float("inf")})
    far = np.eye(4)
    far[0, 3] = 5.0                                    # out of reach: no solution, no error
    res = symkin.ik_all(robot, far)
    assert res.count == 0 and res.solutions.shape == (0, 6)
    res = symkin.ik(robot, far, method="analytic")
    assert not res.success and res.solutions == []


def test_cli_all(capsys):
    assert cli.main(["ik", "ur5", "--target-q", "0.1,0.2,0.3,0.4,0.5,0.6", "--all", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) >= {"robot", "solutions", "within_limits", "count", "time_s"}
    assert d["robot"] == "ur5" and d["count"] == 8 == len(d["solutions"]) == len(d["within_limits"])
    assert min(max(abs(math.remainder(a - b, 2 * math.pi)) for a, b in zip(s, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
               for s in d["solutions"]) < 1e-9
    # unreachable: exit 1, valid JSON with no solution
    assert cli.main(["ik", "ur5", "--pose", "5,0,0,0,0,0", "--all", "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["count"] == 0 and d["solutions"] == [] and d["within_limits"] == []
    # the Panda with q7 given, within the limits only
    q = "0.1,0.2,0.3,-1.4,0.5,0.6,0.7"
    assert cli.main(["ik", "panda", "--target-q", q, "--all", "--free", "q7=0.7", "--within-limits", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["count"] >= 1 and all(d["within_limits"]) and all(abs(s[6] - 0.7) < 1e-15 for s in d["solutions"])
    # text output
    assert cli.main(["ik", "puma560", "--target-q", "0.1,0.2,0.3,0.4,0.5,0.6", "--all"]) == 0
    assert "8 solution(s) (spherical wrist)" in capsys.readouterr().out
    # bad input: one error line, exit 2
    for argv in (["ik", "panda", "--target-q", q, "--all"],
                 ["ik", "panda", "--target-q", q, "--all", "--free", "q7"],
                 ["ik", "panda", "--target-q", q, "--all", "--free", "q7=nan"],
                 ["ik", "ur5", "--pose", "1,0,0,0,0,nan", "--all"],
                 ["ik", "ur5", "--target-q", "0,0,0,0,0,0", "--within-limits"],
                 ["ik", "panda", "--target-q", q, "--free", "q7=0.7"]):
        assert cli.main(argv) == 2
        out = capsys.readouterr()
        assert out.out == "" and out.err.startswith("error:") and out.err.count("\n") == 1


def test_the_polish_twists_are_the_logarithms():
    """The polish's batched body twists (every branch: theta near 0, below and above the series'
    1e-3, generic, near pi, pi) against symkin.lie.log_se3 and, independently, exp_se3(twist) = T."""
    from symkin import lie
    from symkin.engines import NUMPY
    from symkin.inverse_kinematics.closed_form.solve import _log_se3_batch
    rng = np.random.default_rng(3)
    poses = []
    for angle in (0.0, 1e-9, 1e-5, 9e-4, 1.1e-3, 0.5, 2.0, np.pi - 2e-3, np.pi - 1e-4, np.pi):
        for _ in range(5):
            axis = rng.normal(size=3)
            T = np.eye(4)
            T[:3, :3] = lie.exp_so3(axis / np.linalg.norm(axis) * angle, NUMPY)
            T[:3, 3] = rng.normal(size=3)
            poses.append(T)
    poses = np.array(poses)
    twists = _log_se3_batch(poses)
    for T, V in zip(poses, twists):
        assert np.abs(V - np.asarray(lie.log_se3(T, NUMPY)).reshape(-1)).max() < 1e-12
        assert np.abs(np.asarray(lie.exp_se3(V.reshape(6, 1), NUMPY)) - T).max() < 1e-12


def test_a_polish_that_never_improves_returns_the_start(monkeypatch):
    """When no Newton step lowers the error (here every step is made not finite, so none is ever kept), the
    polish returns each starting configuration itself, with its own errors: the pose of a returned q has the
    errors reported with it."""
    import symkin
    from symkin.inverse_kinematics.closed_form import solve
    robot = symkin.load("ur5")
    Q0 = np.random.default_rng(11).uniform(-2, 2, size=(5, 6))
    v = solve._Verifier(robot, np.eye(4), False, [], 6)
    v.T = v.fk((Q0[0] + 0.05).reshape(1, 6))[0]
    T_q, pe, re = v.errors(Q0)
    monkeypatch.setattr(solve, "_least_squares", lambda A, b: np.full((len(A), A.shape[2]), np.nan))
    out = v.polish(Q0.copy(), T_q, pe, re, 1e-10)
    assert len(out) == len(Q0)
    for q0, (q, p, r), p0, r0 in zip(Q0, out, pe, re):
        assert np.array_equal(q, q0) and (p, r) == (float(p0), float(r0))
        _, pq, rq = v.errors(q.reshape(1, 6))
        assert (float(pq[0]), float(rq[0])) == (p, r)


def test_the_polish_steps_are_numpys_least_squares():
    """The polish's batched least-squares step against ``np.linalg.lstsq(rcond=1e-12)`` row by row, and
    independently the normal equations: square (6x6) and position-only (3x6, 3x3) systems, full-rank and
    rank-deficient (a singular configuration: a zero and a 1e-14-relative singular value)."""
    from symkin.inverse_kinematics.closed_form.solve import _least_squares
    rng = np.random.default_rng(5)
    for m, s in ((6, 6), (3, 6), (3, 3), (6, 5)):
        A = rng.normal(size=(40, m, s))
        for k, tiny in ((1, 0.0), (2, 1e-14), (3, 1e-13)):
            U, S, Vt = np.linalg.svd(A[k], full_matrices=False)
            S[-1] = tiny * S[0]
            A[k] = (U * S) @ Vt
        b = rng.normal(size=(40, m))
        X = _least_squares(A, b)
        for Ak, bk, x in zip(A, b, X):
            want = np.linalg.lstsq(Ak, bk, rcond=1e-12)[0]
            assert np.abs(x - want).max() <= 1e-9 * max(1.0, np.abs(want).max()), (m, s)
            # the residual is orthogonal to the columns of A (the normal equations)
            assert np.abs(Ak.T @ (Ak @ x - bk)).max() < 1e-9 * np.abs(Ak).max() * max(1.0, np.abs(bk).max())
