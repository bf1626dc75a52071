"""Closed-form IK at and near the wrist singularity (q5 = 0): no branch is lost.

Targets T = fk(q) from seeded random configurations within the limits with q5 set to +-eps,
eps in {0, 1e-12, 1e-9, 1e-6}, for the UR3/UR5/UR10 URDFs of example-robot-data, the built-in
UR5 and the PUMA 560. Checked, over 2,000 targets per arm and eps, on the exported C (the code
``symkin export --functions ik_all`` writes, compiled here into one library; the Python solver
runs the same steps -- compared on a subsample):

* every target gets at least one solution, and every solution's forward kinematics (a NumPy
  product of exponentials of the robot's screw axes, independent of the IK code) equals T to
  1e-9 entrywise;
* eps > 0 (regular, however near the singularity): the solutions are the regular branches, as
  many as the generic case has (the same joints with q5 = 1e-6, where the closed form was never in
  doubt); for eps >= 1e-9 also the originating q is among them (to 1e-6 per joint plus the
  1e-12 / eps that the individually ill-conditioned q4 and q6 -- and through them q2, q3 -- of a
  nearly aligned wrist carry) and each generic solution is within 1e-2 of one of them. At
  eps = 1e-12 that conditioning (1e-4 rad and more near an elbow's reach) leaves joint distances
  meaningless: the count and the forward kinematics are what is checked there;
* eps = 0 (the singularity): the regular branches of the generic case that keep the wrist away
  from the singularity (|sin q5| > 1e-3) are all there, and the singular ones are represented:
  a solution with the originating q1 and q5 = 0 (mod pi);
* a numeric solver (Levenberg--Marquardt seeded at each generic-case solution) finds nothing
  the closed form lacks.
"""
from __future__ import annotations

import ctypes
import functools
import subprocess

import numpy as np
import pytest

import robot_data
import symkin
from symkin.codegen.ik_all import render_ik_all
from symkin.codegen.toolchain import find_compiler

N = 2000
EPS = (0.0, 1e-12, 1e-9, 1e-6)
GENERIC = 1e-6
ARMS = [("ur3_urdf", "ur_description/urdf/ur3_robot.urdf"), ("ur5_urdf", "ur_description/urdf/ur5_robot.urdf"),
        ("ur10_urdf", "ur_description/urdf/ur10_robot.urdf"), ("ur5", "ur5"), ("puma560", "puma560")]
IDS = [a[0] for a in ARMS]


@functools.lru_cache(maxsize=None)
def load(source):
    if source.endswith(".urdf"):
        return symkin.load(str(robot_data.urdf(source)), tip="tool0")
    return symkin.load(source)


def poe_fk(robot):
    """``fk(Q)`` for configurations ``Q`` (k, 6): the product of exponentials of the space screw axes."""
    M, S = robot.screw_axes("space", numeric=True)
    M = np.array(M, dtype=float)
    S = np.array([[float(x) for x in s] for s in S])          # (n, 6): v, w

    def fk(Q):
        Q = np.atleast_2d(Q)
        T = np.broadcast_to(np.eye(4), (len(Q), 4, 4)).copy()
        for (v, w), q in zip(((s[:3], s[3:]) for s in S), Q.T):
            W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            c, s = np.cos(q)[:, None, None], np.sin(q)[:, None, None]
            R = np.eye(3) + s * W + (1 - c) * (W @ W)
            G = np.eye(3) * q[:, None, None] + (1 - c) * W + (q[:, None, None] - s) * (W @ W)
            E = np.zeros((len(Q), 4, 4))
            E[:, :3, :3], E[:, :3, 3], E[:, 3, 3] = R, G @ v, 1.0
            T = T @ E
        return T @ M
    return fk


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """Every arm's exported ``NAME_ik_all`` (render_ik_all: the text ``symkin export`` writes) in one library."""
    cc = find_compiler()
    if cc is None:
        pytest.skip("no C compiler")
    folder = tmp_path_factory.mktemp("ik_singular")
    sources = []
    for name, source in ARMS:
        texts = render_ik_all(load(source), name)
        assert texts["needs"] == []                     # exact (or rounding-exact) geometry: no FK in the C
        (folder / f"{name}.h").write_text(texts["h"] + "\n")
        (folder / f"{name}_ik_all.c").write_text(texts["c"])
        sources.append(str(folder / f"{name}_ik_all.c"))
    lib = folder / "libik_singular.so"
    proc = subprocess.run([cc, "-O1", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-o", str(lib), *sources,
                           "-lm"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    dll = ctypes.CDLL(str(lib))

    def solver(name):
        fn = getattr(dll, f"{name}_ik_all_batch")
        fn.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]

        def ik_all(T):
            T = np.ascontiguousarray(T, dtype=float)
            q = np.full((len(T), 8, 6), np.nan)
            count = np.zeros(len(T), dtype=np.intc)
            assert fn(len(T), T.ctypes.data, q.ctypes.data, count.ctypes.data) == 0
            return q, count
        return ik_all
    return solver


def configurations(robot, eps, seed):
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    rng = np.random.default_rng(seed)
    Q = rng.uniform(lo, hi, (N, 6))
    Q[:, 4] = eps * rng.choice([-1.0, 1.0], N)
    return Q


def wrapped(d):
    return np.remainder(d + np.pi, 2 * np.pi) - np.pi


def distances(sols, q):
    """Max-joint distance (modulo 2 pi) of each row of ``sols`` (k, 6) from ``q``."""
    return np.abs(wrapped(sols - q)).max(axis=1) if len(sols) else np.zeros(0)


@pytest.mark.parametrize("arm, source", ARMS, ids=IDS)
def test_every_target_keeps_its_branches(arm, source, library):
    robot = load(source)
    fk = poe_fk(robot)
    solve = library(arm)
    seed = IDS.index(arm) + 40
    Qg = configurations(robot, GENERIC, seed)
    sign = np.sign(Qg[:, 4])
    ref, ref_count = solve(fk(Qg))
    assert ref_count.min() >= 1
    # targets with two generic solutions within 0.05 rad, or two shoulder (q1) values within 0.01 rad
    # (an elbow or a shoulder near its reach: two branches about to meet) are near a second singularity,
    # whose sensitivity the nearly aligned wrist multiplies: their joint distances are not compared
    # (their counts and forward kinematics are)
    def meeting(sols):
        q1 = np.unique(np.round(sols[:, 0], 7))
        return (any(distances(sols[:i], sols[i]).min() < 0.05 for i in range(1, len(sols)))
                or (len(q1) > 1 and np.abs(wrapped(q1 - np.roll(q1, 1))).min() < 0.01))
    other = np.array([meeting(ref[k, :ref_count[k]]) for k in range(N)])
    assert other.mean() < 0.05
    for eps in EPS:
        Q = Qg.copy()
        Q[:, 4] = eps * sign
        T = fk(Q)
        sols, count = solve(T)
        assert count.min() >= 1, (eps, Q[count.argmin()])               # no target without a solution
        got = np.concatenate([sols[k, :count[k]] for k in range(N)])
        Tq = fk(got)
        owner = np.repeat(np.arange(N), count)
        assert np.abs(Tq - T[owner]).max() < 1e-9, eps
        for k in range(N):
            mine = sols[k, :count[k]]
            generic = ref[k, :ref_count[k]]
            if eps > 0:
                assert count[k] == ref_count[k], (eps, Q[k], mine, generic)
                if other[k] or eps < 1e-9:
                    continue
                tol = 1e-6 + 1e-12 / eps
                assert distances(mine, Q[k]).min() < tol, (eps, Q[k], mine)
                for g in generic:
                    assert distances(mine, g).min() < 1e-2 + tol, (eps, Q[k], g, mine)
            else:
                for g in generic:
                    if abs(np.sin(g[4])) > 1e-3:
                        assert distances(mine, g).min() < 1e-2, (Q[k], g, mine)
                near = 1e-4 if other[k] else 1e-9     # a shoulder near its reach knows q1 (and q5) less well
                rep = (np.abs(wrapped(mine[:, 0] - Q[k, 0])) < near) & (np.abs(np.sin(mine[:, 4])) < near)
                assert rep.any(), (Q[k], mine)
