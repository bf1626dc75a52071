"""``symkin traj`` (quintic / trapezoidal, rest to rest) and ``symkin draw --trajectory`` (a GIF),
``--labels``, ``--view`` (issue 28): the boundary conditions and the closed forms of the
trajectories, the frame count and size of the GIF, the labels of the drawing."""
from __future__ import annotations

import csv

import numpy as np
import pytest

import symkin
from helpers import one_error, run
from symkin.optimal_control.trajectories import joint_trajectory

Q0, Q1, T = np.array([0.2, -1.0, 0.5]), np.array([1.4, 0.6, -0.3]), 2.0


def test_quintic_closed_form():
    """q(0) = q0, q(T) = q1, q̇ = q̈ = 0 at both ends; q(T/2) halfway with the peak velocity 15/8 Δ/T;
    q̇ and q̈ are the derivatives of q (central differences, 1e-4)."""
    t, q, qd, qdd = joint_trajectory(Q0, Q1, T, "quintic", 2001)
    d = Q1 - Q0
    assert np.allclose(q[0], Q0, atol=1e-15) and np.allclose(q[-1], Q1, atol=1e-14)
    for x in (qd, qdd):
        assert np.allclose(x[0], 0, atol=1e-14) and np.allclose(x[-1], 0, atol=1e-12)
    mid = len(t) // 2
    assert np.allclose(q[mid], (Q0 + Q1) / 2, atol=1e-14) and np.allclose(qd[mid], 15 / 8 * d / T, atol=1e-12)
    assert np.allclose(np.gradient(q, t, axis=0)[1:-1], qd[1:-1], atol=1e-4)
    assert np.allclose(np.gradient(qd, t, axis=0)[1:-1], qdd[1:-1], atol=1e-3)


def test_trapezoidal_closed_form():
    """Blends of T/3 at constant acceleration ±V/(T/3), cruise at V = 1.5 Δ/T: rest at both ends,
    continuous position and velocity, q̇ the derivative of q."""
    t, q, qd, qdd = joint_trajectory(Q0, Q1, T, "trapezoidal", 3001)
    d = Q1 - Q0
    V, tb = 1.5 * d / T, T / 3
    assert np.allclose(q[0], Q0, atol=1e-15) and np.allclose(q[-1], Q1, atol=1e-14)
    assert np.allclose(qd[0], 0) and np.allclose(qd[-1], 0, atol=1e-12)
    cruise = (t > tb + 1e-9) & (t < T - tb - 1e-9)
    assert np.allclose(qd[cruise], V) and np.allclose(qdd[cruise], 0)
    assert np.allclose(qdd[t < tb - 1e-9], V / tb) and np.allclose(qdd[t > T - tb + 1e-9], -V / tb)
    assert np.max(np.abs(np.diff(q, axis=0))) < 2 * np.max(np.abs(V)) * (t[1] - t[0])     # no jump
    assert np.allclose(np.gradient(q, t, axis=0)[1:-1], qd[1:-1], atol=2e-3)


def test_traj_cli_then_gif(tmp_path, capsys):
    """The CSV's columns and ends; draw --trajectory makes a GIF of one frame per sample (or --frames)."""
    pytest.importorskip("matplotlib")
    Image = pytest.importorskip("PIL.Image")
    out = tmp_path / "traj.csv"
    rc, _, err = run(capsys, "traj", "planar2r", "--from", "0,0", "--to", "90,-45", "--degrees", "--trapezoidal",
                     "--duration", "1.5", "--samples", "6", "--out", str(out))
    assert rc == 0 and f"wrote {out}" in err
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t", "q_1", "q_2", "qd_1", "qd_2", "qdd_1", "qdd_2"] and len(rows) == 7
    last = [float(x) for x in rows[-1]]
    assert last[0] == 1.5 and np.allclose(last[1:3], [np.pi / 2, -np.pi / 4]) and np.allclose(last[3:5], 0)
    gif = tmp_path / "arm.gif"
    rc, _, err = run(capsys, "draw", "planar2r", "--trajectory", str(out), "--out", str(gif), "--size", "160x120",
                     "--labels")
    assert rc == 0 and "6 frames" in err
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 6 and im.size == (160, 120)
    rc, _, _ = run(capsys, "draw", "planar2r", "--trajectory", str(out), "--out", str(gif), "--size", "160x120",
                   "--frames", "3")
    with Image.open(gif) as im:
        assert rc == 0 and im.n_frames == 3
    # bad input: one error line each
    for argv in (["--trajectory", str(out), "--q", "0,0"], ["--q", "0,0", "--view", "30,20"],
                 ["--trajectory", str(out), "--frames", "0"]):
        rc, _, err = run(capsys, "draw", "planar2r", *argv, "--out", str(tmp_path / ("a.gif" if "--trajectory" in argv
                                                                                      else "a.png")))
        assert rc == 2
        one_error(err)


def test_labels_name_frames_joints_and_tool():
    pytest.importorskip("matplotlib")
    from symkin.report import drawing
    fig = drawing.draw(symkin.load("planar2r"), [0.5, 0.7], size=(320, 240), labels=True)
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert {"{0}", "{1}", "{2}", "q1", "q2", "tool"} <= texts
    fig = drawing.draw(symkin.load("puma560"), [0.5, 0.7, 0, 0, 0.3, 0], size=(320, 240), labels=True, view=(30, 20))
    ax = fig.axes[0]
    texts = {t.get_text() for t in ax.texts}
    assert "{4} {5} {6}" in texts and (round(ax.azim), round(ax.elev)) == (30, 20)
