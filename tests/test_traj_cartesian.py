"""``symkin traj --cartesian`` (issue 28): the tool on the straight line between two poses, with a
quintic or trapezoidal timing law, the orientation by slerp, the joints by inverse kinematics.

Checked against the planar elbow's closed forms (Spong, Hutchinson & Vidyasagar: its inverse
kinematics, Jacobian and its derivative, written out here) and, for the Puma 560, against the line
itself (the tool point on it to 1e-9) and SciPy's ``Slerp`` for the orientation."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import symkin
from helpers import run
from symkin.optimal_control.cartesian import LineError, cartesian_trajectory

A1, A2 = 1.0, 0.8      # planar2r's link lengths a1, a2 (checked below)


def _s(tau):
    """The quintic timing law 10 τ³ − 15 τ⁴ + 6 τ⁵ and its rates (per unit τ)."""
    return 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5, 30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4, \
        60 * tau - 180 * tau ** 2 + 120 * tau ** 3


def _fk2(q):
    return np.array([A1 * math.cos(q[0]) + A2 * math.cos(q[0] + q[1]), A1 * math.sin(q[0]) + A2 * math.sin(q[0] + q[1])])


def test_planar2r_line_is_spongs_closed_form():
    r = symkin.load("planar2r")
    assert [float(r.parameter_values[r.symbol(a)]) for a in ("a1", "a2")] == [A1, A2]
    q0, q1, T = np.array([0.3, 1.2]), np.array([1.1, 0.6]), 2.0
    t, q, qd, qdd, poses = cartesian_trajectory(r, q0, q1, T, "quintic", 41)
    p0, p1 = _fk2(q0), _fk2(q1)
    for k, tk in enumerate(t):
        s, sd, sdd = _s(tk / T)
        sd, sdd = sd / T, sdd / T ** 2
        p = p0 + (p1 - p0) * s
        # Spong's inverse kinematics of the 2R elbow (elbow up as at q0: q2 > 0)
        c2 = (p @ p - A1 ** 2 - A2 ** 2) / (2 * A1 * A2)
        q2 = math.acos(c2)
        q1_ = math.atan2(p[1], p[0]) - math.atan2(A2 * math.sin(q2), A1 + A2 * math.cos(q2))
        assert np.allclose(q[k], [q1_, q2], atol=1e-9, rtol=0)
        assert np.allclose(_fk2(q[k]), p, atol=1e-9, rtol=0)                         # on the line
        a, b = q[k]
        s1, c1, s12, c12 = math.sin(a), math.cos(a), math.sin(a + b), math.cos(a + b)
        J = np.array([[-A1 * s1 - A2 * s12, -A2 * s12], [A1 * c1 + A2 * c12, A2 * c12]])
        assert np.allclose(J @ qd[k], (p1 - p0) * sd, atol=1e-9, rtol=0)
        w1, w12 = qd[k][0], qd[k][0] + qd[k][1]
        Jd = np.array([[-A1 * c1 * w1 - A2 * c12 * w12, -A2 * c12 * w12],
                       [-A1 * s1 * w1 - A2 * s12 * w12, -A2 * s12 * w12]])
        assert np.allclose(J @ qdd[k] + Jd @ qd[k], (p1 - p0) * sdd, atol=1e-9, rtol=0)
    assert np.allclose(q[-1], q1, atol=1e-9) and np.allclose(qd[[0, -1]], 0, atol=1e-12)


def test_puma560_line_and_slerp():
    from scipy.spatial.transform import Rotation, Slerp
    r = symkin.load("puma560")
    q0, q1, T = np.array([0, 0.5, -2.5, 0.2, 0.6, 0.1]), np.array([0.6, 0.2, -2.9, -0.3, 0.9, 0.5]), 2.0
    t, q, qd, qdd, poses = cartesian_trajectory(r, q0, q1, T, "trapezoidal", 31)
    fk, jac = r.numeric("fk"), r.numeric("jacobian")
    T0, T1 = np.asarray(fk(q0)), np.asarray(fk(q1))
    slerp = Slerp([0, 1], Rotation.from_matrix([T0[:3, :3], T1[:3, :3]]))
    w = T0[:3, :3] @ Rotation.from_matrix(T0[:3, :3].T @ T1[:3, :3]).as_rotvec()   # ω / ṡ (base frame)
    tb = T / 3
    for k, tk in enumerate(t):
        # the trapezoidal law of s from 0 to 1: cruise 1.5/T, blends of T/3
        a = 1.5 / T / tb
        s, sd = (0.5 * a * tk ** 2, a * tk) if tk <= tb else \
            (1 - 0.5 * a * (T - tk) ** 2, a * (T - tk)) if tk >= T - tb else (1.5 / T * (tk - tb / 2), 1.5 / T)
        X = np.asarray(fk(q[k]))
        assert np.allclose(X[:3, 3], T0[:3, 3] + (T1[:3, 3] - T0[:3, 3]) * s, atol=1e-9, rtol=0)   # on the line
        assert np.allclose(X[:3, :3], slerp([s]).as_matrix()[0], atol=1e-9, rtol=0)
        v = np.asarray(jac(q[k])) @ qd[k]
        assert np.allclose(v, np.r_[(T1[:3, 3] - T0[:3, 3]) * sd, w * sd], atol=1e-9, rtol=0)
    assert np.allclose(np.asarray(fk(q[-1])), T1, atol=1e-9)
    # q̈ is the rate of q̇ (central differences of a finer line at the cruise, where q̈ is smooth)
    t2, q2, qd2, qdd2, _ = cartesian_trajectory(r, q0, q1, T, "quintic", 201)
    fd = (qd2[2:] - qd2[:-2]) / (t2[2] - t2[0])
    assert np.allclose(fd, qdd2[1:-1], atol=2e-3 * np.abs(qdd2).max())


def test_redundant_and_unreachable_lines_are_refused():
    with pytest.raises(LineError, match="redundant"):
        cartesian_trajectory(symkin.load("panda"), np.zeros(7), np.ones(7) * 0.1, 1.0)
    # planar2r from an elbow-up pose to a point it reaches only through the stretched (singular) arm
    with pytest.raises(LineError, match="singular|reaches"):
        cartesian_trajectory(symkin.load("planar2r"), [0.0, 0.5], [math.pi, 0.5], 1.0, samples=101)


def test_traj_cli_cartesian(tmp_path, capsys):
    out, png = tmp_path / "line.csv", tmp_path / "line.png"
    rc, _, err = run(capsys, "traj", "planar2r", "--from", "0.3,1.2", "--to", "1.1,0.6", "--cartesian",
                     "--samples", "21", "--out", str(out), "--plot", str(png))
    assert rc == 0, err
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t", "q_1", "q_2", "qd_1", "qd_2", "qdd_1", "qdd_2"] and len(rows) == 22
    last = np.array(rows[-1][1:3], float)
    assert np.allclose(last, [1.1, 0.6], atol=1e-9)
    from PIL import Image
    assert Image.open(png).size == (700, 900)                  # q, q̇, q̈ and the tool's x, y, z
    rc, _, err = run(capsys, "traj", "panda", "--from", "0,0,0,-1.5,0,1.5,0", "--to", "0.1,0,0,-1.4,0,1.5,0",
                     "--cartesian", "--out", str(tmp_path / "p.csv"))
    assert rc == 2 and err.startswith("error: --cartesian: panda has 7 joints") and err.count("\n") == 1
    assert not (tmp_path / "p.csv").exists()
