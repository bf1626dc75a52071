"""``repr(robot)``: a short summary (name, joints, convention, the joint table), and the Jupyter forms (issue 28)."""
from __future__ import annotations


import symkin
from symkin.io.spec import load_spec_text


def test_repr_is_the_summary():
    r = symkin.load("puma560")
    text = repr(r)
    lines = text.splitlines()
    assert lines[0] == "puma560: 6 joints (RRRRRR), standard DH"
    assert "Denavit-Hartenberg table" in text and "3  a_3  -π/2  d_3  q_3" in text
    assert len(lines) < 20 and "Inertial(" not in text and "Joint(" not in text
    md = r._repr_markdown_()
    assert md.startswith("# puma560: 6 joints") and "| 3 | $a_{3}$ |" in md
    tex = r._repr_latex_()
    assert r"\documentclass" not in tex and r"\begin{tabular}" in tex


def test_repr_of_other_conventions_and_prismatic_joints():
    assert repr(symkin.load("stanford")).splitlines()[0] == "stanford: 6 joints (RRPRRR), standard DH"
    text = repr(symkin.load("panda"))
    assert "modified, Craig" in text and "7  π/2" in text
    r = load_spec_text("name: slider\nconvention: poe\nhome: {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n"
                       "joints:\n  - {name: x, type: prismatic, axis: [1, 0, 0]}\n")
    assert repr(r).startswith("slider: 1 joints (P), product of exponentials")


def test_repr_of_a_floating_base():
    text = repr(symkin.load("planar2r", floating_base=True))
    assert text.splitlines()[0] == "planar2r: nq = 9, nv = 8, standard DH"
    assert "root_joint (free)" in text and "q2 (revolute)" in text
