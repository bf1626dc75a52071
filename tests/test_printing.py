"""Textbook printing and ``symkin derive``: shorthand, trigonometric collapse, determinants,
the three formats (LaTeX compiled by a real TeX engine), size budgets on big arms.
(The big arms' documents -- determinism, completeness, JSON, PDF -- are in test_derive_textbook.py.)"""
from __future__ import annotations

import os
import random
import re
import shutil
import subprocess
import warnings

import numpy as np
import pytest
import sympy as sp

import symkin
from symkin import printing as P
from symkin.cli import main


def derive(capsys, *args):
    rc = main(["derive", *args])
    out, err = capsys.readouterr()
    assert rc == 0, err
    return out


_JACOBIAN_TEXT: dict = {}


def derive_jacobian(capsys, name):
    """``symkin derive NAME --jacobian``'s text, run once per module (the tests that read it share it)."""
    if name not in _JACOBIAN_TEXT:
        _JACOBIAN_TEXT[name] = derive(capsys, name, "--jacobian")
    return _JACOBIAN_TEXT[name]


def _random_point(robot, seed):
    rng = random.Random(seed)
    syms = set(robot.q) | set(robot.parameters)
    return {s: rng.uniform(-2.0, 2.0) for s in syms}


# ----------------------------------------------------------------------------- the shorthand


def test_planar2r_text_shows_textbook_fk_and_det(capsys):
    out = derive(capsys, "planar2r", "--format", "text")
    assert "T_0^2" in out
    assert "a_1 c_1 + a_2 c_12" in out           # x of the tool
    assert "a_1 s_1 + a_2 s_12" in out           # y of the tool
    assert "det J = a_1 a_2 s_2" in out
    assert "q_2 = 0 or q_2 = π" in out           # the singular configurations, named
    # the legend says what the shorthand means
    assert "c_12 = cos(q_1 + q_2)" in out and "s_1 = sin(q_1)" in out


def test_planar3r_collapses_three_angle_sums(capsys):
    out = derive(capsys, "planar3r", "--fk", "--jacobian")
    assert "c_123" in out and "s_123" in out
    assert "a_1 c_1 + a_2 c_12 + a_3 c_123" in out
    assert "det J = a_1 a_2 s_2" in out          # rows v_x, v_y, w_z: the classic result


def test_no_shorthand(capsys):
    out = derive(capsys, "planar2r", "--fk", "--no-shorthand")
    assert "cos(q_1 + q_2)" in out
    assert "c_12" not in out and "Notation" not in out


def test_numeric_substitutes_the_spec_values(capsys):
    out = derive(capsys, "planar2r", "--fk", "--numeric")
    # a1 = 1.0, a2 = 0.8 in the spec
    assert re.search(r"1\.0 c_1 \+ 0\.8 c_12|c_1 \+ 0\.8 c_12", out), out
    assert "a_1 c_1" not in out


def test_textbook_joint_symbols(capsys, tmp_path):
    """--joint-symbols textbook: θ_i for revolute, d_i for prismatic joints (Spong's Stanford arm)."""
    out = derive(capsys, "stanford", "--jacobian", "--joint-symbols", "textbook")
    det_line = next(line for line in out.splitlines() if line.startswith("det J = "))
    assert det_line.endswith(" = d_3² s_2 s_5"), det_line   # through the wrist blocks: (-d_3² s_2) (-s_5)
    assert "d_3 = q3 (joint 3)" in out and "c_1 = cos(θ_1)" in out
    tex = derive(capsys, "stanford", "--fk", "--joint-symbols", "textbook", "--format", "latex")
    assert r"\theta_{1}" in tex and "d_{3}" in tex


def test_names_of_urdf_joints_are_index_based():
    from robot_data import urdf
    robot = symkin.load(str(urdf("panda_description/urdf/panda.urdf")), tip="panda_link8")
    n = P.Notation(robot)
    assert [j.text() for j in n.joints[:3]] == ["q_1", "q_2", "q_3"]
    assert P.text(sp.cos(robot.q[0] + robot.q[1]), n) == "c_12"
    assert P.latex(robot.qd[0], n) == r"\dot{q}_{1}"


def test_rates_and_greek_names():
    robot = symkin.load("planar2r")
    n = P.Notation(robot)
    assert P.text(robot.qd[0], n) == "q\u0307_1"
    assert P.latex(robot.qdd[1], n) == r"\ddot{q}_{2}"
    assert P.text(sp.Symbol("alpha1") * sp.cos(robot.q[0]) ** 2, n) == "α_1 c_1²"
    assert P.latex(sp.sin(robot.q[0] + robot.q[1]) ** 2, n) == "s_{12}^{2}"


def test_a_memoised_print_notes_its_shorthand_again_and_follows_the_notation():
    """A document prints each element in several formats: the second print of an expression comes
    from the notation's memo, and must still put its shorthand in the legend (after the legend was
    reset for the next format) and must change when what printing depends on changes."""
    robot = symkin.load("planar2r")
    n = P.Notation(robot)
    q1, q2 = robot.q
    e = sp.cos(q1 + q2) * sp.sin(q1) + sp.Symbol("a1") * q2
    first = P.text(e, n)
    assert n.used.keys() == {("c", (1, 2)), ("s", (1,))}
    n.reset()
    assert P.text(e, n) == first and n.used.keys() == {("c", (1, 2)), ("s", (1,))}
    n.reset()
    assert P.latex(e, n) == r"a_{1} q_{2} + s_{1} c_{12}" and len(n.used) == 2
    n.shorthand = False                       # the memo is emptied: the long form, and no legend
    n.reset()
    assert "cos(q_1 + q_2)" in P.text(e, n) and not n.used
    n.shorthand = True
    f = sp.Symbol("K1") * sp.cos(q2) + sp.Symbol("K2") * sp.sin(q1)
    assert P.text(f, n) == "K_1 c_2 + K_2 s_1"
    n.constant_rank = {sp.Symbol("K2"): 0, sp.Symbol("K1"): 1}   # a document that names constants: the textbook order
    fresh = P.Notation(robot)
    fresh.constant_rank = dict(n.constant_rank)
    assert P.text(f, n) == P.text(f, fresh) == "K_2 s_1 + K_1 c_2"

# ----------------------------------------------------------------------------- simplification


def test_collapse_trig_identities():
    a, b, c = sp.symbols("a b c", real=True)
    assert P.collapse_trig(sp.cos(a) * sp.cos(b) - sp.sin(a) * sp.sin(b)) == sp.cos(a + b)
    assert P.collapse_trig(sp.sin(a) * sp.cos(b) + sp.cos(a) * sp.sin(b)) == sp.sin(a + b)
    assert P.collapse_trig(3 * sp.sin(a) ** 2 + 3 * sp.cos(a) ** 2) == 3
    three = sp.expand(sp.expand_trig(sp.cos(a + b + c)))
    assert P.collapse_trig(three) == sp.cos(a + b + c)
    # never produces sums with repeated angles (2a + b): those are not textbook shorthand
    out = P.collapse_trig(sp.cos(a) * sp.cos(a + b) - sp.sin(a) * sp.sin(a + b))
    assert out == sp.expand(sp.cos(a) * sp.cos(a + b) - sp.sin(a) * sp.sin(a + b)) or not out.has(2 * a)


@pytest.mark.parametrize("name", ["planar3r", "stanford", "puma560", "ur5"])
def test_collapse_is_exact_on_kinematics(name):
    """The collapsed FK and Jacobian equal the raw ones at random points (seeded; 1e-9 is float round-off)."""
    robot = symkin.load(name)
    T, J = robot.forward_kinematics(), robot.jacobian()
    for M in (T, J):
        S = P.simplify(M, collect=list(robot.parameters))
        assert S.complete
        for seed in range(2):
            pt = _random_point(robot, seed)
            diff = np.array((S.value - M).xreplace(pt), dtype=float)
            assert np.max(np.abs(diff)) < 1e-9


def test_factored_determinants_match_textbooks():
    """det J in the textbooks' factored forms (Spong et al.), and equal to the numeric det."""
    cases = {
        "stanford": lambda q, p: q[2] ** 2 * sp.sin(q[1]) * sp.sin(q[4]),
        "puma560": lambda q, p: p["a2"] * (p["a3"] * sp.sin(q[2]) + p["d4"] * sp.cos(q[2]))
        * (p["a2"] * sp.cos(q[1]) + p["a3"] * sp.cos(q[1] + q[2]) - p["d4"] * sp.sin(q[1] + q[2])) * sp.sin(q[4]),
    }
    for name, closed in cases.items():
        robot = symkin.load(name)
        p = {str(s): s for s in robot.parameters}
        J = robot.jacobian()
        det = P.factored_determinant(J)
        expected = closed(list(robot.q), p)
        assert sp.expand(sp.expand_trig(det - expected)) == 0, (name, det)
        pt = _random_point(robot, 3)
        assert abs(float(det.xreplace(pt)) - float(np.linalg.det(np.array(J.xreplace(pt), dtype=float)))) < 1e-9
    assert sp.count_ops(det) < 40     # printed as a product of short factors


def test_expansion_budget_is_a_size_not_a_time():
    """An expansion over its term budget stops at once, the same way on any machine."""
    from symkin.printing.trigpoly import TooLarge, TrigAlgebra
    x = sp.symbols("x0:20", real=True)
    big = sp.Mul(*[sp.cos(xi) + sp.sin(xi) for xi in x])             # 2^20 terms when expanded
    alg = TrigAlgebra(list(x), max_terms=5000)
    with pytest.raises(TooLarge):                    # stops at the budget: no 2^20-term expansion
        alg.expand(big)
    small = TrigAlgebra(list(x), max_terms=5000).expand(sp.Mul(*[sp.cos(xi) + sp.sin(xi) for xi in x[:12]]))
    assert len(small) == 2 ** 12


def test_simplify_falls_back_to_the_raw_form():
    x = sp.symbols("x0:40", real=True)
    big = sp.Mul(*[sp.cos(xi) + sp.sin(xi) for xi in x[:14]])        # 2^14 terms when expanded
    S = P.simplify(big, max_terms=4000)
    assert not S.complete and S.value == big
    smaller = sp.Mul(*[sp.cos(xi) + sp.sin(xi) for xi in x[:8]])
    S = P.simplify(smaller, max_terms=4000)                          # within the budget it expands
    point = {xi: 0.1 * k for k, xi in enumerate(x[:8])}
    assert S.complete and abs(float((S.value - smaller).subs(point))) < 1e-12


# ----------------------------------------------------------------------------- sections and formats


def test_dynamics_section_of_the_2r_arm(capsys):
    out = derive(capsys, "planar2r", "--dynamics")
    # Spong eq. 7.87: d11 = m1 lc1^2 + m2 (a1^2 + lc2^2 + 2 a1 lc2 c2) + I1 + I2 (with the link
    # inertias about the COM), d12 = m2 (lc2^2 + a1 lc2 c2) + I2, d22 = m2 lc2^2 + I2
    assert "I_1 + I_2 + a_1² m_2 + 2 a_1 lc_2 m_2 c_2 + lc_1² m_1 + lc_2² m_2" in out
    assert "I_2 + a_1 lc_2 m_2 c_2 + lc_2² m_2" in out
    # h = -m2 a1 lc2 s2: C = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]]
    assert "-a_1 lc_2 m_2 s_2 (q̇_1 + q̇_2)" in out
    # the velocity terms of the equations of motion: (C qd)_1 = h qd2 (2 qd1 + qd2), (C qd)_2 = -h qd1^2
    assert "- a_1 lc_2 m_2 s_2 q̇_2 (2 q̇_1 + q̇_2)" in out and "+ a_1 lc_2 m_2 s_2 q̇_1²" in out
    assert "τ_1 = " in out and "τ_2 = " in out
    # Christoffel symbols c_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2: c_112 = dM_11/dq_2 / 2
    assert "c_112" not in out                      # the Christoffel symbols: behind --christoffel
    out = derive(capsys, "planar2r", "--dynamics", "--christoffel")
    assert "c_112 = -a_1 lc_2 m_2 s_2" in out and "c_211 = a_1 lc_2 m_2 s_2" in out
    assert out.index("C(q, q̇) =") < out.index("c_112") < out.index("\ng(q) =")


def test_markdown_math_is_balanced_and_has_no_raw_functions(capsys):
    out = derive(capsys, "planar2r", "--format", "markdown")
    assert out.count("$$") % 2 == 0 and out.count("$$") >= 8
    assert all(line == "$$" for line in out.splitlines() if "$$" in line)   # display math on its own lines
    for block in re.findall(r"\$\$\n(.*?)\n\$\$", out, flags=re.S):
        assert block.strip() and block.count("{") == block.count("}")
    for line in out.splitlines():
        if "$$" not in line:
            assert line.count("$") % 2 == 0, line          # inline math closed on its line
    # no raw SymPy function text: only the legend's LaTeX \cos( ... ) / \sin( ... )
    assert not re.search(r"(?<!\\)\b(cos|sin)\(", out)
    assert "q1" not in out and "**" not in out
    assert r"\begin{bmatrix}" in out and "a_{1} c_{1} + a_{2} c_{12}" in out


def test_out_is_atomic_and_format_follows_the_suffix(tmp_path, capsys):
    target = tmp_path / "p.tex"
    assert main(["derive", "planar2r", "--fk", "--out", str(target)]) == 0
    text = target.read_text()
    assert text.startswith("%") and r"\documentclass" in text and text.rstrip().endswith(r"\end{document}")
    assert sorted(os.listdir(tmp_path)) == [".symkin-manifest.json", "p.tex"]   # no temporary file left behind
    assert main(["derive", "planar2r", "--fk", "--out", str(tmp_path / "eqs")]) == 0   # no suffix: text
    assert (tmp_path / "eqs").read_text().startswith("planar2r: symbolic")
    capsys.readouterr()
    for out, words in ((tmp_path / "missing" / "x.md", "does not exist"), (tmp_path, "is a directory"),
                       (tmp_path / "x.docx", "no format for '.docx'")):
        assert main(["derive", "planar2r", "--fk", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error:") and err.count("\n") == 1 and words in err, err
    assert main(["derive", "planar2r", "--fk", "--out", str(tmp_path / "x.docx"), "--format", "markdown"]) == 0
    assert sorted(os.listdir(tmp_path)) == [".symkin-manifest.json", "eqs", "p.tex", "x.docx"]


def test_bad_robot_is_one_error_line(capsys):
    assert main(["derive", "no_such_robot"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1


# ----------------------------------------------------------------------------- LaTeX, compiled


def _tex_engine():
    for name in ("pdflatex", "lualatex"):
        path = shutil.which(name)
        if path:
            return path
    return None


HOSTILE_URDF = """<robot name="hostile">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="\\input{/etc/hostname} $x^2$ 100%&#10;&#10;#_{}" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="`code` &lt;b&gt;" type="revolute"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.mark.parametrize("name", ["planar2r", "hostile"])
def test_latex_compiles(name, tmp_path):
    """A small built-in, and a URDF whose joint names are TeX commands, math, blank lines: text.
    (The big arms compile, and are checked for their fonts, in test_derive_textbook.py.)"""
    if name == "hostile":
        (tmp_path / "hostile.urdf").write_text(HOSTILE_URDF)
        name = str(tmp_path / "hostile.urdf")
    engine = _tex_engine()
    if engine is None:
        msg = "no TeX engine (pdflatex/lualatex) installed: the LaTeX output was not compiled"
        warnings.warn(msg)
        pytest.skip(msg)
    stem = os.path.basename(name).split(".")[0]
    tex = tmp_path / f"{stem}.tex"
    assert main(["derive", name, "--format", "latex", "--out", str(tex)]) == 0
    if stem == "hostile":
        text = tex.read_text()
        assert r"\textbackslash{}input\{/etc/hostname\}" in text and "\\input{/etc" not in text
    r = subprocess.run([engine, "-interaction=nonstopmode", "-halt-on-error", tex.name], cwd=tmp_path,
                       capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stdout[-3000:]
    pdf = tmp_path / f"{stem}.pdf"
    assert pdf.is_file() and pdf.read_bytes()[:5] == b"%PDF-"


def test_names_from_a_urdf_print_on_one_line(tmp_path, capsys):
    (tmp_path / "hostile.urdf").write_text(HOSTILE_URDF)
    out = derive(capsys, str(tmp_path / "hostile.urdf"), "--fk")
    rows = [line for line in out.splitlines() if "revolute" in line]
    assert len(rows) == 2 and "100% #_{}" in rows[0]      # the blank lines are gone, the text kept


# ----------------------------------------------------------------------------- big arms


def test_urdf_arm_has_clean_numbers_and_a_factored_det(capsys):
    """A URDF's rpy = pi/2 leaves 6e-17 and 5e-12 in the constants; the printer chops them."""
    from robot_data import urdf
    path = str(urdf("ur_description/urdf/ur5_robot.urdf"))
    out = derive(capsys, path, "--tip", "tool0", "--jacobian")
    assert "e-1" not in out                         # no 6.12323e-17 noise
    det_line = next(line for line in out.splitlines() if line.startswith("det J = "))
    assert "s_3" in det_line and "s_5" in det_line  # elbow and wrist singularities
    assert "q_5 = 0 or q_5 = π" in out


def test_a_tiny_budget_falls_back_instead_of_hanging(capsys):
    """With a budget of 10 terms little can be expanded: what is over it prints as computed, det J
    says why, and the document says where the full expressions are -- the same on any machine."""
    out = derive(capsys, "stanford", "--fk", "--jacobian", "--budget", "10")
    assert "T_0^6" in out and "det J" in out and "is over the size budget (10 terms" in out
    assert "Where the full expressions are" in out and "symkin export stanford" in out
    assert out == derive(capsys, "stanford", "--fk", "--jacobian", "--budget", "10")
    for bad in ("0", "-3", "1.5"):
        assert main(["derive", "stanford", "--budget", bad]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error:") and "--budget" in err and err.count("\n") == 1


def test_float_round_off_left_by_simplification_is_dropped():
    """Puma 560's g_1 is 0; its float terms cancel only to ~1e-16 (a 2,935-operation expression)."""
    from symkin.printing.numbers import clean
    from symkin.printing.pipeline import Simplifier
    robot = symkin.load("puma560")
    assert Simplifier(robot).simplify(robot.gravity_vector()[0]).value == 0
    c = sp.Symbol("c")
    assert clean(6.7e-16 * c + 59.35 * c ** 2, scale=170.0) == sp.Float(59.35) * c ** 2
    assert clean(4e-05 * c, scale=9.81) == sp.Float(4e-05) * c          # real coefficients stay
    assert clean(-1.0 * (1.0 * c + 0.2)) == -(c + sp.Float(0.2))         # no 1.0 factors


def test_the_puma_elbow_singularity_is_solved_and_named(capsys):
    """a_3 s_3 + d_4 c_3 = 0 (Spong): q_3 = atan2(-d_4, a_3) or atan2(d_4, -a_3), the arm stretched or folded."""
    from symkin import kinematics as kin
    robot = symkin.load("puma560")
    a3, d4 = sp.symbols("a3 d4", real=True)
    q3 = robot.q[2]
    f = a3 * sp.sin(q3) + d4 * sp.cos(q3)
    assert kin.first_harmonic(f, q3) == (a3, d4)
    for g in (sp.sin(q3), sp.sin(q3) ** 2 + sp.cos(q3), sp.sin(q3) + 1, sp.sin(q3) * sp.cos(robot.q[1])):
        assert kin.first_harmonic(g, q3) is None
    sols = kin.singular_configurations(f, list(robot.q))[f]
    assert [s[q3] for s in sols] == [sp.atan2(-d4, a3), sp.atan2(d4, -a3)]
    for s in sols:                                  # both zero the factor, for the spec's numbers
        value = f.subs(s).subs({a3: 0.0203, d4: 0.4318})
        assert abs(float(value)) < 1e-12
    out = derive_jacobian(capsys, "puma560")
    line = next(l for l in out.splitlines() if "a_3 s_3 + d_4 c_3 = 0" in l)
    assert "q_3 = atan2(-d_4, a_3) or q_3 = atan2(d_4, -a_3)" in line and "stretched out or folded back" in line


@pytest.mark.parametrize("name, factor, words", [
    ("puma560", "a_2 c_2 + a_3 c_23 - d_4 s_23 = 0",
     "the origin of frame 4, the same point as that of frames 5 and 6, lies in the plane of the axes of "
     "joints 1 and 2: the shoulder singularity"),
    ("ur5", "a_2 c_2 + a_3 c_23 + d_5 s_234 = 0",
     "the origin of frame 5 lies in the plane of the axes of joints 1 and 2: the shoulder singularity"),
])
def test_shoulder_singularities_are_named(capsys, name, factor, words):
    out = derive_jacobian(capsys, name)
    line = next(l for l in out.splitlines() if factor in l)
    assert words in line, line


def test_a_factor_of_no_known_kind_gets_no_name():
    from symkin import kinematics as kin
    robot = symkin.load("puma560")
    q = robot.q
    assert kin.singular_plane(robot, sp.cos(q[1]) + sp.sin(q[2]) + sp.Rational(1, 3)) is None
    a2 = {str(s): s for s in robot.parameters}["a2"]
    assert kin.singular_plane(robot, a2 * sp.cos(q[1]) + sp.sin(q[1] + q[2])) is None
    assert kin.singular_plane(robot, 2 * (sp.cos(q[1]) * a2 + sp.cos(q[1] + q[2]) * 0.0203
                                          - 0.4318 * sp.sin(q[1] + q[2])))[0] == 4   # scaled: still found
