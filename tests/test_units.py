"""``--degrees`` (``deg=True``) and the configuration warnings: a --q that looks like degrees or lies
outside the joint limits is one ``warning:`` line each, and the value is still computed."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from helpers import run
import symkin
from symkin.units import check_configuration, to_radians

A1, A2 = 1.0, 0.8          # planar2r's link lengths (symkin/robots/planar2r.yaml)


def planar_xy(q1, q2):
    """The 2R arm's tool position, the textbook closed form (Spong, Example 3.1)."""
    return A1 * math.cos(q1) + A2 * math.cos(q1 + q2), A1 * math.sin(q1) + A2 * math.sin(q1 + q2)


def test_eval_degrees_matches_the_closed_form(capsys):
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", "90,45", "--degrees", "--json")
    assert rc == 0 and err == ""
    T = np.array(json.loads(out)["value"])
    assert np.allclose(T[:2, 3], planar_xy(math.pi / 2, math.pi / 4), atol=1e-12)


def test_degree_like_q_warns_and_still_computes(capsys):
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", "90,45", "--json")
    assert rc == 0
    lines = err.splitlines()
    assert any(ln.startswith("warning: --q: q1 = 90, q2 = 45 rad") and "--degrees" in ln for ln in lines), err
    assert all(ln.startswith("warning: ") for ln in lines)
    T = np.array(json.loads(out)["value"])
    assert np.allclose(T[:2, 3], planar_xy(90.0, 45.0), atol=1e-9)       # computed as radians, as given


def test_outside_limits_warns(capsys):
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", "3.5,0", "--json")
    assert rc == 0 and err.count("\n") == 1
    assert err.startswith("warning: --q: q1 = 3.5 outside [-3.14159, 3.14159] rad") and "computed anyway" in err
    assert np.allclose(np.array(json.loads(out)["value"])[:2, 3], planar_xy(3.5, 0.0), atol=1e-12)


def test_within_limits_is_quiet(capsys):
    rc, _, err = run(capsys, "eval", "puma560", "jacobian", "--q", "0.1,0.2,0.3,0.4,0.5,0.6")
    assert rc == 0 and err == ""


def test_ik_pose_and_seed_in_degrees(capsys):
    rc, out, _ = run(capsys, "ik", "puma560", "--pose", "0.4,0.1,0.3,0,180,0", "--degrees", "--json")
    rc2, out2, _ = run(capsys, "ik", "puma560", "--pose", f"0.4,0.1,0.3,0,{math.pi!r},0", "--json")
    assert rc == rc2 == 0
    assert np.allclose(json.loads(out)["q"], json.loads(out2)["q"], atol=1e-9)


def test_draw_takes_degrees(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    rc, _, err = run(capsys, "draw", "planar2r", "--q", "30,-60", "--degrees", "--out", str(tmp_path / "a.png"))
    assert rc == 0 and "warning" not in err and (tmp_path / "a.png").stat().st_size > 0


def test_api_deg_and_prismatic_untouched():
    robot = symkin.load("planar2r")
    T = robot.evaluate("fk", [90, 45], deg=True)
    assert np.allclose(T[:2, 3], planar_xy(math.pi / 2, math.pi / 4), atol=1e-12)
    scara = symkin.load("scara")
    kinds = [j.type.value for j in scara.coordinates]
    q = to_radians(scara, [90.0] * scara.n)
    for x, kind in zip(q, kinds):
        assert x == (pytest.approx(math.pi / 2) if kind == "revolute" else 90.0)


def test_check_configuration_warns_through_warnings():
    robot = symkin.load("planar2r")
    with pytest.warns(UserWarning, match="degrees"):
        check_configuration(robot, [7.0, 0.0])
