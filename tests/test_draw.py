"""``symkin draw``: a PNG of the requested size; the geometry it draws is the arm's own."""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest

import symkin
from symkin.cli import main

pytest.importorskip("matplotlib")


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


@pytest.mark.parametrize("robot,q,size", [
    ("planar2r", "0.5,1.0", "640x480"),           # 2-D
    ("puma560", "0,0.3,-0.5,0,0.4,0", "500x400"),  # 3-D
])
def test_draw_writes_a_png_of_the_requested_size(tmp_path, robot, q, size, capsys):
    out = tmp_path / "arm.png"
    assert main(["draw", robot, "--q", q, "--out", str(out), "--ellipsoid", "--size", size]) == 0
    w, h = (int(v) for v in size.split("x"))
    assert png_size(out) == (w, h)
    # written atomically (no temporary left); the manifest records it as symkin's
    assert sorted(p.name for p in tmp_path.iterdir()) == [".symkin-manifest.json", "arm.png"]
    assert "wrote" in capsys.readouterr().err


def test_default_size(tmp_path):
    out = tmp_path / "p.png"
    assert main(["draw", "planar3r", "--q", "0.1,0.2,0.3", "--out", str(out)]) == 0
    assert png_size(out) == (800, 600)


@pytest.mark.parametrize("args,words", [
    (["--q", "0.1", "--out", "x.png"], "2 joints"),
    (["--q", "0.1,0.2", "--out", "x.png", "--size", "big"], "--size"),
    (["--q", "0.1,0.2", "--out", "x.jpg"], "PNG"),
    (["--q", "0.1,zz", "--out", "x.png"], "not a number"),
    (["--q", "0.1,0.2", "--out", "no_dir/x.png"], "does not exist"),
    (["--q", "0.1,0.2", "--out", "a_dir.png"], "is a directory"),
])
def test_bad_input_is_one_error_line(tmp_path, capsys, args, words, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_dir.png").mkdir()
    assert main(["draw", "planar2r", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and words in err and len(err.strip().splitlines()) == 1


def test_geometry_is_the_textbook_2r_arm():
    """The drawn joint origins are (0,0), (a1 c1, a1 s1), (a1 c1 + a2 c12, ...) with a1 = 1.0, a2 = 0.8."""
    from symkin.report.drawing import arm_geometry, is_planar
    robot = symkin.load("planar2r")
    q1, q2 = 0.7, -1.1
    poses, Jv = arm_geometry(robot, [q1, q2])
    o = np.array([T[0:3, 3] for T in poses])
    expected = [[0, 0, 0], [math.cos(q1), math.sin(q1), 0],
                [math.cos(q1) + 0.8 * math.cos(q1 + q2), math.sin(q1) + 0.8 * math.sin(q1 + q2), 0]]
    assert np.allclose(o[:3], expected, atol=1e-12)
    assert np.allclose(o[3], o[2])                   # no tool offset
    assert is_planar(poses)
    # linear Jacobian rows: derivative of the tip position
    assert np.allclose(Jv[0:2, :], [[-expected[2][1], -0.8 * math.sin(q1 + q2)],
                                    [expected[2][0], 0.8 * math.cos(q1 + q2)]], atol=1e-12)


def test_ellipse_axes_are_the_singular_values(tmp_path):
    """The ellipse is U diag(s) of J_v (2R: w = a1 a2 |s2| = product of the semi-axes before scaling)."""
    from symkin.report import drawing
    robot = symkin.load("planar2r")
    fig = drawing.draw(robot, [0.2, 1.3], ellipsoid=True, size=(300, 200))
    title = fig.axes[0].get_title()
    w = float(title.split("w = ")[1].split(";")[0])
    assert math.isclose(w, 1.0 * 0.8 * abs(math.sin(1.3)), rel_tol=1e-3)      # 4 significant digits printed
    assert tuple(int(v) for v in fig.get_size_inches() * fig.dpi) == (300, 200)


def test_a_floating_base_robot_is_drawn_at_its_nq_configuration(tmp_path, capsys):
    """``--q`` of a free-flyer robot has nq entries (base position, unit quaternion, joints): drawn from the
    base's pose, no link from the world to the floating base. It was refused ('the robot has nv joints')."""
    from symkin.report.drawing import tree_geometry
    robot = symkin.load("planar2r", floating_base=True)
    q = [0.2, -0.1, 0.5, 0.0, 0.0, 0.6, 0.8, 0.7, -1.1]
    poses, segments, _ = tree_geometry(robot, q)
    from symkin.engines import NUMPY
    from symkin.joints import quaternion_matrix
    assert np.allclose(poses[1][:3, 3], q[:3]) and np.allclose(poses[1][:3, :3], quaternion_matrix(NUMPY, *q[3:7]))
    assert all(a != 0 for a, _ in segments)                   # nothing from the world frame
    out = tmp_path / "floating.png"
    text = ",".join(str(x) for x in q)
    assert main(["draw", "planar2r", "--floating-base", "--q", text, "--out", str(out)]) == 0
    assert png_size(out) == (800, 600)
    capsys.readouterr()
    bad = ",".join(str(x) for x in q[:6] + [2.0] + q[7:])
    assert main(["draw", "planar2r", "--floating-base", "--q", bad, "--out", str(tmp_path / "b.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "norm 2" in err and len(err.strip().splitlines()) == 1
    traj = tmp_path / "t.csv"
    traj.write_text("t," + ",".join(f"q_{i}" for i in range(1, 10)) + "\n0," + text + "\n")
    assert main(["draw", "planar2r", "--floating-base", "--trajectory", str(traj), "--out", str(tmp_path / "a.gif")]) == 2
    err = capsys.readouterr().err
    assert "multi-DoF joints (nq = 9)" in err and len(err.strip().splitlines()) == 1
