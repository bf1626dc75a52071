""""Did you mean ...?" in every unknown-name error: one ``error:`` line naming the closest match, exit 2."""
from __future__ import annotations

import pytest

from helpers import one_error, run
from robot_data import urdf
from symkin.suggest import QUANTITY_ALIASES, closest, did_you_mean, tool_frame

Q6 = "0,0,0,0,0,0"


@pytest.mark.parametrize("word, choices, expected", [
    ("pumma560", ["panda", "puma560", "ur5"], "puma560"),
    ("Jacobian", ["fk", "jacobian", "M"], "jacobian"),       # case-insensitive when unambiguous
    ("m", ["M", "C", "g"], "M"),
    ("jac", ["fk", "jacobian", "jacobian_dot"], "jacobian"),   # alias before prefix
    ("jacobi", ["fk", "jacobian", "jacobian_dot"], "jacobian"),  # ambiguous prefix: difflib's nearer one
    ("zzz", ["fk", "jacobian", "M"], None),                    # nothing near: no wild guess
    ("fk", ["fk", "M"], "fk"),
])
def test_closest(word, choices, expected):
    assert closest(word, choices, QUANTITY_ALIASES) == expected


def test_case_is_not_guessed_when_ambiguous():
    assert closest("M", ["m", "M2", "x"]) == "m"                 # the only case-insensitive match
    assert closest("a", ["A", "a1", "b"]) == "A"
    assert did_you_mean("x", ["x", "y"]) == ""                  # a known name needs no suggestion


def test_aliases_of_other_tools():
    names = ["fk", "jacobian", "M", "C", "g", "tau", "qdd"]
    assert closest("mass", names, QUANTITY_ALIASES) == "M"
    assert closest("rnea", names, QUANTITY_ALIASES) == "tau"
    assert closest("aba", names, QUANTITY_ALIASES) == "qdd"
    assert closest("gravity", names, QUANTITY_ALIASES) == "g"
    assert closest("fkine", names, QUANTITY_ALIASES) == "fk"


def test_tool_frame():
    assert tool_frame(["ee_link", "tool0"]) == "tool0"
    assert tool_frame(["left_finger", "gripper_tcp"]) == "gripper_tcp"
    assert tool_frame(["a", "b"]) is None


@pytest.mark.parametrize("argv, suggestion", [
    (["eval", "pumma560", "fk", "--q", Q6], "did you mean 'puma560'?"),
    (["eval", "puma560", "Jacobian", "--q", Q6], "did you mean 'jacobian'?"),
    (["eval", "panda", "mass", "--q", "0,0,0,0,0,0,0"], "did you mean 'M'?"),
    (["eval", "puma560", "fk", "--q", Q6, "--link", "lnk6"], "did you mean 'link6'?"),
    (["eval", "puma560", "jacobian", "--q", Q6, "--frame", "bodyy"], "did you mean 'body'?"),
    (["eval", "puma560", "jacobian", "--q", Q6, "--frmae", "body"], "did you mean '--frame'?"),
    (["evl", "puma560"], "did you mean 'eval'?"),
    (["derive", "planar2r", "--section", "jacobain"], "did you mean 'jacobian'?"),
    (["derive", "planar2r", "--format", "latx"], "did you mean 'latex'?"),
    (["export", "planar2r", "--functions", "MM", "--out", "unused"], "did you mean 'M'?"),
    (["eval", "planar2r", "M", "--q", "0,0", "--param", "a11=1"], "did you mean 'a1'?"),
])
def test_cli_suggests(capsys, tmp_path, monkeypatch, argv, suggestion):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == ""
    assert suggestion in one_error(err)


def test_no_suggestion_when_nothing_is_near(capsys):
    rc, _, err = run(capsys, "eval", "puma560", "zzzz", "--q", Q6)
    assert rc == 2 and "did you mean" not in one_error(err) and "quantities: fk" in err


def test_file_name_typo(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my_arm.yaml").write_text("name: x\n")
    rc, _, err = run(capsys, "eval", "my_amr.yaml", "fk", "--q", "0")
    assert rc == 2 and "did you mean 'my_arm.yaml'?" in one_error(err)


def test_urdf_tip_lock_and_several_tips(capsys):
    path = str(urdf("ur_description/urdf/ur5_robot.urdf"))
    rc, _, err = run(capsys, "eval", path, "fk", "--q", Q6, "--tip", "tool00")
    assert rc == 2 and "did you mean 'tool0'?" in one_error(err)
    rc, _, err = run(capsys, "eval", path, "fk", "--q", Q6, "--lock", "shoulder_pan=0")
    assert rc == 2 and "did you mean 'shoulder_pan_joint'?" in one_error(err)
    rc, _, err = run(capsys, "eval", path, "fk", "--q", Q6)
    assert rc == 2 and "probably 'tool0'" in one_error(err)
