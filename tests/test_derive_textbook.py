"""``symkin derive`` for the big arms (issue 14): the same bytes on any load and hash seed, every element
of M, g and T printed, the JSON equal to ``symkin eval``, the PDF at the body font size, named constants,
numbers and prose, sections, progress, formats and bad input.

The documents of the big arms are derived once per session in fresh processes (the determinism test
derives puma560 and ur5 a second time, with a clock that jumps an hour at every reading and another
``PYTHONHASHSEED``)."""
from __future__ import annotations

import ast
import io
import json
import math
import os
import random
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import symkin
from symkin.cli import main
from symkin.printing import display_width

import fresh_python
from run_once import once

ROOT = Path(__file__).resolve().parents[1]
FORMATS = ("text", "latex", "markdown", "json")
SCRIPT = r"""
import itertools, sys, time
if sys.argv[4] == "slow-clock":
    # a machine far slower than any real one: every reading of every clock is an hour after the last
    # (a derivation whose output depended on elapsed time -- a time budget -- would print differently)
    for name in ("perf_counter", "monotonic", "time", "process_time", "thread_time"):
        ticks = itertools.count(1)
        setattr(time, name, lambda ticks=ticks: 3600.0 * next(ticks))
        setattr(time, name + "_ns", lambda ticks=ticks: 3600 * 10**9 * next(ticks))
import symkin
from symkin.report.derivation import derive, Options
name, out, tip = sys.argv[1], sys.argv[2], (sys.argv[3] or None)
result = derive(symkin.load(name, tip=tip), [], Options())
for fmt in ("text", "latex", "markdown", "json"):
    with open(f"{out}.{fmt}", "w", encoding="utf-8") as fh:
        fh.write(result.render(fmt))
"""


def _ur10():
    from robot_data import urdf
    return str(urdf("ur_description/urdf/ur10_robot.urdf"))


def _derive_files(name, directory, seed, tip=None, slow_clock=False):
    """Derive ``name`` in a fresh process (``PYTHONHASHSEED=seed``; a fork of the zygote of that seed,
    tests/fresh_python.py, which has imported SymPy but nothing of symkin), optionally with every clock
    jumping an hour at each reading; the four formats as ``{fmt: text}``."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    stem = directory / f"{Path(name).stem}-{seed}"
    argv = [name, str(stem), tip or "", "slow-clock" if slow_clock else "real-clock"]
    script = directory / f"derive-{Path(name).stem}-{seed}.py"
    script.write_text(f"import sys\nsys.argv[1:] = {argv!r}\n" + SCRIPT, encoding="utf-8")
    rc, output = fresh_python.run(script, directory, env=env, timeout=900, hash_seed=seed)
    assert rc == 0, output[-3000:]
    return {fmt: Path(f"{stem}.{fmt}").read_text(encoding="utf-8") for fmt in FORMATS}


@pytest.fixture(scope="session")
def documents(tmp_path_factory):
    """``documents(name)``: the four formats of the full derivation of a built-in (or ``"ur10"``), derived
    once per test run (shared by the pytest-xdist workers, tests/run_once.py)."""
    directory = tmp_path_factory.mktemp("derive")
    cache = {}

    def get(name):
        if name not in cache:
            def build(folder):
                if name == "ur10":
                    _derive_files(_ur10(), folder, 0, tip="tool0")
                else:
                    _derive_files(name, folder, 0)
            folder = once(tmp_path_factory, f"derive-{name}", build)
            stem = Path(_ur10() if name == "ur10" else name).stem
            cache[name] = {fmt: (folder / f"{stem}-0.{fmt}").read_text(encoding="utf-8") for fmt in FORMATS}
        return cache[name]
    get.directory = directory
    return get


# ----------------------------------------------------------------------------- determinism
@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_same_bytes_under_load_and_another_hash_seed(documents, name):
    """Simplification is bounded by sizes, not by the clock: a machine too slow for any time budget
    (every clock reading an hour after the last: what CPU load does to a time budget, to the extreme)
    and another set/dict order of SymPy's objects print the very same document in every format."""
    first = documents(name)
    second = _derive_files(name, documents.directory, 4242, slow_clock=True)
    for fmt in FORMATS:
        assert first[fmt] == second[fmt], fmt


# ----------------------------------------------------------------------------- completeness
def _quantity_elements(doc, key, rows=None, upper=False):
    q = doc["quantities"][key]
    rows = len(q) if rows is None else rows
    if q and not isinstance(q[0], list):
        return {f"{key}[{i + 1}]": q[i] for i in range(rows)}
    return {f"{key}[{i + 1},{j + 1}]": q[i][j] for i in range(rows) for j in range(len(q[i]))
            if not upper or j >= i}


@pytest.mark.parametrize("name", ["puma560", "stanford", "ur5"])
def test_every_element_of_M_g_and_T_is_printed(documents, name):
    """No ⋯ and nothing left unsimplified; each non-zero element of M (upper triangle), g and T
    (the rows of R and p) is an equation of the document -- or the whole matrix is."""
    docs = documents(name)
    text = docs["text"]
    assert "⋯" not in text.replace("A_1 A_2 ⋯ A_6", ""), name
    assert "over the size budget" not in text and "unsimplified" not in text
    data = json.loads(docs["json"])
    printed = {e["name"]: e["expr"] for e in data["equations"]}
    for key, rows, upper in (("M", None, True), ("g", None, False), ("T", 3, False)):
        if key in printed:
            continue                                    # printed whole
        for element, expr in _quantity_elements(data, key, rows, upper).items():
            if expr != "0":
                assert printed.get(element) == expr, (name, element)
    # and the text shows them: M_11 = ..., r_11 = ... (or the matrix)
    assert re.search(r"^M_11 = |^M\(q\) = ", text, re.M) and re.search(r"^r_11 = |T_0\^6 = ", text, re.M)


def test_panda_prints_every_element_and_says_where_c_is(documents):
    """The Panda (7 joints): T_0^7 and M element by element, C over the default budget (its 100-odd
    Christoffel symbols would fill a hundred pages): their definition and the generated code instead."""
    text = documents("panda")["text"]
    assert "A_7" in text and "T_0^7 = A_1 A_2 ⋯ A_7" in text and re.search(r"^r_11 = ", text, re.M)
    assert re.search(r"^M_11 = ", text, re.M) and re.search(r"^M_77 = ", text, re.M)
    assert "⋯" not in text.replace("A_1 A_2 ⋯ A_7", "")
    assert "over the size budget" in text and "symkin export panda" in text and "c_ijk = ½" in text


# ----------------------------------------------------------------------------- what is printed is what is computed
#: what the JSON's expressions may contain: arithmetic, these functions and constants, and names (the
#: constants, the parameters, the joints)
_FUNCTIONS = {"sin": math.sin, "cos": math.cos, "tan": math.tan, "sqrt": math.sqrt, "exp": math.exp,
              "atan2": math.atan2, "Abs": abs, "pi": math.pi, "E": math.e}
_NODES = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd,
          ast.Call, ast.Name, ast.Load, ast.Constant)


def _numeric(text):
    """The expression ``text`` (SymPy's ``str`` form, as the JSON holds it) as a Python function of a
    ``{name: float}`` mapping: parsed by Python's own parser into a tree that may hold only arithmetic,
    the functions of ``_FUNCTIONS``, names and numbers (checked node by node) -- a reading independent of
    SymPy's, and fast on the Panda's thousands of terms."""
    tree = ast.parse(text, mode="eval")
    for node in ast.walk(tree):
        assert isinstance(node, _NODES), (type(node).__name__, text[:200])
        if isinstance(node, ast.Constant):
            assert isinstance(node.value, (int, float)), text[:200]
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name) and node.func.id in _FUNCTIONS and not node.keywords
    code = compile(tree, "<json>", "eval")
    return lambda values: eval(code, {"__builtins__": {}, **_FUNCTIONS}, values)  # noqa: S307 (checked above)


def _as_numbers(data, robot):
    """The JSON's quantities as functions of q (the named constants from their definitions in the spec's
    values, then the expressions), read without SymPy."""
    values = {k: float(v["value"]) for k, v in data["symbols"].items() if v["kind"] == "parameter"}
    for c in data["constants"]:                       # in order: a constant uses only the ones before it
        values[c["name"]] = float(_numeric(c["definition"])(dict(values)))
    qs = [k for k, v in sorted(((k, v) for k, v in data["symbols"].items() if v["kind"] == "joint position"),
                               key=lambda kv: kv[1]["index"])]
    assert len(qs) == robot.n

    def fn(key):
        raw = data["quantities"][key]
        if key == "M":                  # symmetric: each element once
            assert all(raw[i][j] == raw[j][i] for i in range(robot.n) for j in range(i))
        rows = raw if isinstance(raw[0], list) else [[x] for x in raw]
        cells = [[_numeric(str(x)) for x in row] for row in rows]

        def at(*q):
            env = dict(values, **dict(zip(qs, map(float, q))))
            out = np.array([[float(c(env)) for c in row] for row in cells])
            return out if isinstance(raw[0], list) else out.ravel()
        return at
    return fn


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_json_equals_symkin_eval(documents, name, capsys):
    """The JSON's M, g and T (in the named constants, then the spec's values) equal ``symkin eval``'s
    at seeded random states, to 1e-9 relative to max(1, |value|)."""
    data = json.loads(documents(name)["json"])
    assert not re.search(r"\b(Symbol|Float|Integer|Rational|Mul|Add)\(", documents(name)["json"])   # srepr-free
    robot = symkin.load(name)
    fn = _as_numbers(data, robot)
    rng = np.random.default_rng(7)
    for key, quantity in (("M", "M"), ("g", "g"), ("T", "fk")):
        f = fn(key)
        for _ in range(3):
            q = rng.uniform(-2.0, 2.0, robot.n)
            assert main(["eval", name, quantity, "--q", ",".join(repr(float(x)) for x in q), "--json"]) == 0
            expected = np.array(json.loads(capsys.readouterr().out)["value"], dtype=float)
            got = np.array(f(*q), dtype=float).reshape(expected.shape)
            assert np.max(np.abs(got - expected)) <= 1e-9 * max(1.0, np.max(np.abs(expected))), (name, key)


# ----------------------------------------------------------------------------- numbers
JUNK = [re.compile(r"(?<![\d.])1\.0(?!\d)"), re.compile(r"e-1\d"), re.compile(r"10\^\{-1\d\}")]


@pytest.mark.parametrize("name", ["puma560", "ur5", "ur10"])
def test_no_float_junk(documents, name):
    """No ``1.0`` factors and no round-off (``4.89659e-12`` in the UR10 URDF's tool transform) in any
    printed format (the JSON keeps full precision)."""
    docs = documents(name)
    for fmt in ("text", "latex", "markdown"):
        for pattern in JUNK:
            m = pattern.search(docs[fmt])
            assert m is None, (name, fmt, docs[fmt][max(0, m.start() - 80):m.end() + 40])
    if name == "ur10":
        assert "T_tool = " in docs["text"]


def test_numbers_print_as_a_textbook_prints_them(documents):
    from symkin.printing.numbers import clean, float_latex, float_text
    from symkin.printing.pipeline import Simplifier
    assert float_text(3.3e-5) == "3.3e-5" and float_latex(3.3e-5) == r"3.3 \times 10^{-5}"
    assert float_text(1.5e7) == "1.5e7" and float_latex(-2e-6) == r"-2 \times 10^{-6}"
    assert float_text(0.4318) == float_latex(0.4318) == "0.4318"
    docs = documents("puma560")
    assert "3.3e-5" in docs["text"] and r"3.3 \times 10^{-5}" in docs["latex"]      # the motors' J_m
    assert "3.3e-05" not in docs["text"] + docs["latex"]
    # the issue's -1.0 (1.0 d_3 + 0.2): no 1.0 factors survive the pipeline
    robot = symkin.load("stanford")
    d3 = robot.q[2]
    e = Simplifier(robot).simplify(-1.0 * (1.0 * d3 + 0.2) * sp.cos(robot.q[0]) * 1.0).value
    assert "1.0" not in str(e) and sp.expand(e - (-(d3 + 0.2) * sp.cos(robot.q[0]))) == 0
    assert clean(sp.Matrix([[4.89659e-12, 1.0], [0.0922, -1.0]])) == sp.Matrix([[0, 1], [sp.Float(0.0922), -1]])
    # prose math is math in LaTeX, never escaped identifiers (T\_0, z\_{i-1}, J\_v)
    body = re.sub(r"\\texttt\{[^}]*\}", "", docs["latex"])
    assert not re.search(r"[A-Za-z]\\_", body)
    assert "$T_0^{6} = A_1 A_2 \\cdots A_{6}" in docs["latex"]


# ----------------------------------------------------------------------------- layout, PDF
SCALING = re.compile(r"\\(resizebox|scalebox|fitwidth|small|footnotesize|scriptsize|tiny)\b")


@pytest.fixture(scope="session")
def compiled(documents, tmp_path_factory):
    """``compiled(name)``: the folder holding ``d.tex``, ``d.log`` and ``d.pdf`` of the LaTeX
    derivation of ``name``, compiled by pdflatex once per session (skips when pdflatex is absent)."""
    cache = {}

    def get(name):
        if shutil.which("pdflatex") is None:
            pytest.skip("pdflatex is not installed (.ci/run installs texlive-latex-base)")
        if name not in cache:
            folder = tmp_path_factory.mktemp(f"pdf-{name}")
            (folder / "d.tex").write_text(documents(name)["latex"], encoding="utf-8")
            for _ in range(2):                                                        # longtable: twice
                r = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "d.tex"],
                                   cwd=folder, capture_output=True, text=True, timeout=600, errors="replace")
                assert r.returncode == 0, r.stdout[-3000:]
            cache[name] = folder
        return cache[name]
    return get


def _pdf_text(folder, *options):
    if shutil.which("pdftotext") is None:
        pytest.skip("pdftotext is not installed (.ci/run installs poppler-utils)")
    out = folder / ("d%s.txt" % "".join(options).replace("-", "_"))
    subprocess.run(["pdftotext", *options, "d.pdf", out.name], cwd=folder, check=True, timeout=120)
    return out.read_text(encoding="utf-8", errors="replace")


@pytest.mark.parametrize("name", ["puma560", "stanford", "ur5", "panda"])
def test_pdf_keeps_the_body_font_size(documents, compiled, name):
    """Nothing is scaled: no \\resizebox or size command, no line sticking out (the log's overfull
    boxes), and in the PDF no word smaller than a subscript of the 10 pt body font."""
    tex = documents(name)["latex"]
    assert not SCALING.search(tex)
    assert r"\documentclass[10pt]{article}" in tex and "landscape" not in tex          # portrait pages
    folder = compiled(name)
    log = (folder / "d.log").read_text(errors="replace")
    over = [float(x) for x in re.findall(r"Overfull \\hbox \(([\d.]+)pt too wide\)", log)]
    assert max(over, default=0.0) <= 2.0, over
    boxes = re.findall(r'yMin="([\d.]+)" xMax="[\d.]+" yMax="([\d.]+)"', _pdf_text(folder, "-bbox"))
    heights = sorted(float(b) - float(a) for a, b in boxes)
    body = float(np.median(heights))                   # the body text: about 9 pt boxes for 10 pt
    assert 8.0 < body < 10.5, body
    assert heights[0] >= 0.6 * body, heights[:5]       # subscripts (7 pt) are 0.69 of it; a resizebox far less


WORD = re.compile(r'<word xMin="([\d.]+)" yMin="([\d.]+)" xMax="[\d.]+" yMax="([\d.]+)">([^<]*)</word>')


def _typeset_rows_of_m(bbox_html):
    """``{"ij": rows}``: how many lines each element of M takes on the page, from the word boxes of
    ``pdftotext -bbox``. The elements are the display after "The elements of M": each begins with
    the label M, ij, = at the left of the display; each of its lines has a + or − (or the label's =)
    on its baseline, and the sub- and superscripts, a fraction's digits, a tall bracket's pieces sit
    off it. So an element's lines are the distinct baselines (within 4 pt) of the operators between
    its label and the next one, in page order (a line's position, not pdftotext's reading order)."""
    words = []
    for page, body in enumerate(bbox_html.split("<page ")[1:]):
        words += [(page, float(x0), float(y1), w) for x0, _y0, y1, w in WORD.findall(body)]
    text = [w[3] for w in words]
    start = next(i for i in range(len(text) - 3) if text[i:i + 4] == ["The", "elements", "of", "M"])
    end = next(i for i in range(start + 1, len(text)) if text[i] == "The")      # the prose after it
    block = words[start + 4:end]
    labels = [(block[k + 1][3], b) for k, b in enumerate(block[:-2])
              if b[3] == "M" and re.fullmatch(r"\d\d", block[k + 1][3]) and block[k + 2][3] == "="]
    left = min(b[1] for _, b in labels)
    labels = sorted(((ij, b) for ij, b in labels if abs(b[1] - left) < 1), key=lambda lb: (lb[1][0], lb[1][2]))
    baselines = {ij: set() for ij, _ in labels}
    for page, _x, y, w in block:
        if w in ("+", "−", "="):
            owner = [ij for ij, b in labels if (b[0], b[2] - 1) <= (page, y)]
            if owner:
                baselines[owner[-1]].add((page, round(y)))
    rows = {}
    for ij, keys in baselines.items():
        merged = []
        for page, y in sorted(keys):
            if not (merged and merged[-1][0] == page and y - merged[-1][1] <= 4):
                merged.append((page, y))
        rows[ij] = len(merged)
    return rows


@pytest.mark.parametrize("name", ["puma560", "ur5", "stanford"])
def test_pdf_mass_matrix_elements_take_at_most_four_lines(documents, compiled, name):
    """Issue 28: on the page, at the body font size (the test above), every printed element of M(q)
    takes at most four lines, measured on the typeset PDF (:func:`_typeset_rows_of_m`); nothing is
    wider than the text (pdflatex's log: no overfull box), so no line runs into the margin. Every
    element of the LaTeX source is on the page, with as many lines as the source breaks it into."""
    folder = compiled(name)
    log = (folder / "d.log").read_text(errors="replace")
    over = [float(x) for x in re.findall(r"Overfull \\hbox \(([\d.]+)pt too wide\)", log)]
    assert max(over, default=0.0) <= 2.0, over
    tex = documents(name)["latex"]
    assert "The elements of $M(q)$" in tex                   # too wide to print whole: element by element
    pdf = _typeset_rows_of_m(_pdf_text(folder, "-bbox"))
    assert max(pdf.values()) <= 4, {f"M_{ij}": c for ij, c in pdf.items() if c > 4}
    source, key = {}, None
    for line in tex.split("The elements of $M(q)$")[1].split("\\end{align*}")[0].splitlines():
        m = re.match(r"^M_\{(\d\d)\} &= ", line)
        if m:
            key = m.group(1)
            source[key] = 1
        elif line.startswith("&\\quad"):
            source[key] += 1
    assert pdf == source


def test_matrices_that_do_not_fit_print_element_by_element(documents):
    text = documents("puma560")["text"]
    assert "The elements of M(q) (symmetric: the upper triangle):" in text
    assert re.search(r"^M_11 = K_1 \+ K_2 c_2² \+", text, re.M)
    assert "M_21 = " not in text                               # symmetric: upper triangle only
    assert "The other elements are zero: M_45 = M_56 = 0." in text
    assert re.search(r"^A_1 = ⎢", text, re.M)                  # what fits prints whole
    # a long element breaks before + / - into lines of at most 100 columns
    element = False
    for line in text.splitlines():
        element = bool(re.match(r"[MCc]_\d+ = ", line)) or (element and line.startswith("        "))
        if element:
            assert display_width(line) <= 100, line
    # the wrist: its centre, the rotation blocks; C q̇ joint by joint (the c_ijk behind --christoffel)
    assert "A spherical wrist: the axes of joints 4, 5 and 6 meet at the origin of frame 4" in text
    assert "R_0^3 = " in text and "R_3^6 = " in text
    assert re.search(r"^\(C q̇\)_1 = ", text, re.M) and re.search(r"^\(C q̇\)_6 = ", text, re.M)
    assert not re.search(r"^c_112 = ", text, re.M)
    latex = documents("puma560")["latex"]
    assert r"\begin{align*}" in latex and r"&\quad {}" in latex and r"\resizebox" not in latex


# ----------------------------------------------------------------------------- named constants
def test_named_constants_are_listed_with_their_values(documents):
    data = json.loads(documents("puma560")["json"])
    values = {sp.Symbol(k): v["value"] for k, v in data["symbols"].items() if v["kind"] == "parameter"}
    assert len(data["constants"]) >= 10
    for c in data["constants"]:
        assert abs(float(sp.sympify(c["definition"]).xreplace(values)) - c["value"]) < 1e-12 * max(1, abs(c["value"]))
    text = documents("puma560")["text"]
    assert "Named constants" in text and re.search(r"^K_1 = .* = [-\d.]+$", text, re.M)
    assert re.match(r"K_\d+\*cos\(q2\)", data["quantities"]["g"][1])   # Armstrong's g_1 c_2 + ...


def test_group_constants_default_and_switches(capsys):
    def out(*args):
        assert main(["derive", *args, "--quiet"]) == 0
        return capsys.readouterr().out
    sym = out("planar2r", "--section", "M")                    # symbolic inertias: off by default
    assert "K_1" not in sym and "I_1 + I_2 + a_1² m_2" in sym
    forced = out("planar2r", "--section", "M", "--group-constants")
    assert "K_1" in forced and "Named constants" in forced
    off = out("puma560", "--section", "M", "--no-group-constants")
    assert "K_1" not in off and "Named constants" not in off and "M_11 = " in off


def test_constants_hook_takes_preset_names():
    """The hook for base parameters: a preset constant is used wherever its definition (or a simple
    multiple of it) is a coefficient, and new ones continue the numbering."""
    from symkin.report.constants import NamedConstants
    from symkin.report.derivation import Options, derive
    robot = symkin.load("puma560")
    first = json.loads(derive(robot, ["M"], Options()).json())
    k2 = next(c for c in first["constants"] if c["name"] == "K_2")
    beta = sp.Symbol("beta_1", real=True)
    named = NamedConstants(robot.parameter_values, {str(s) for s in robot.parameters})
    named.preset(beta, sp.sympify(k2["definition"]).xreplace({sp.Symbol(str(s)): s for s in robot.parameters}))
    doc = derive(robot, ["M"], Options(constants=named))
    text = doc.text()
    assert "β_1 c_2²" in text and "K_2 c_2²" not in text
    assert re.search(r"^β_1 = 23.45 a_2² - 12.6602 a_2 \+ 2.69627 = 1.60186$", text, re.M)


# ----------------------------------------------------------------------------- sections, formats, API
def test_section_prints_one_quantity(capsys):
    assert main(["derive", "puma560", "--section", "g", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "g(q) = " in out and "M(q)" not in out.replace("M(q) q̈", "") and "Jacobian" not in out
    assert "Denavit-Hartenberg table" not in out and "Named constants" in out
    assert main(["derive", "planar2r", "--section", "T,J", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "T_0^2 = A_1 A_2" in out and "J = " in out and "det J" not in out and "A_1 =" not in out
    assert main(["derive", "planar2r", "--fk", "--section", "g", "--quiet"]) == 0       # flags and sections add up
    out = capsys.readouterr().out
    assert "A_1 =" in out and "g(q) =" in out and "M(q) =" not in out


def test_unknown_section_is_one_error_line(capsys):
    assert main(["derive", "planar2r", "--section", "Q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --section 'Q'") and err.count("\n") == 1
    for name in ("M", "g", "T", "J", "C", "det", "fk", "dynamics"):
        assert name in err


def test_a_new_section_is_a_few_lines(capsys):
    from symkin.report import sections
    from symkin.report.document import Para

    def build(d):
        d.heading("Hello")
        d.add(Para([f"{d.robot.n} joints."]))
    sections.add_group("hello", "a greeting")
    sections.register(sections.Section("hi", "a greeting", build, "hello"), before="table")
    try:
        assert main(["derive", "planar2r", "--hello", "--quiet"]) == 0
        out = capsys.readouterr().out
        assert "Hello\n-----\n\n2 joints." in out and "A_1" not in out
        assert main(["derive", "planar2r", "--section", "hi", "--quiet"]) == 0
        assert "2 joints." in capsys.readouterr().out
        assert main(["derive", "planar2r", "--quiet"]) == 0          # all sections: it runs first
        out = capsys.readouterr().out
        assert out.index("2 joints.") < out.index("Denavit-Hartenberg table")
    finally:
        sections.SECTIONS.pop("hi")
        sections.GROUPS.pop("hello")


def test_pdf_format(tmp_path, capsys):
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex is not installed")
    out = tmp_path / "arm.pdf"
    assert main(["derive", "planar2r", "--out", str(out), "--quiet"]) == 0        # the suffix picks pdf
    assert out.read_bytes()[:5] == b"%PDF-" and sorted(os.listdir(tmp_path)) == [".symkin-manifest.json", "arm.pdf"]
    assert main(["derive", "planar2r", "--format", "pdf"]) == 2                   # needs a file
    assert "--out FILE.pdf" in capsys.readouterr().err


def test_pdf_without_pdflatex_is_one_error_line(tmp_path, capsys, monkeypatch):
    empty = tmp_path / "bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    out = tmp_path / "arm.pdf"
    assert main(["derive", "planar2r", "--format", "pdf", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --format pdf needs pdflatex") and err.count("\n") == 1
    assert "apt-get install texlive-latex-base" in err and not out.exists()


def test_json_format_and_suffix(tmp_path, capsys):
    out = tmp_path / "arm.json"
    assert main(["derive", "planar2r", "--out", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    assert data["robot"] == "planar2r" and data["symbols"]["q1"]["kind"] == "joint position"
    M = sp.Matrix([[sp.sympify(x) for x in row] for row in data["quantities"]["M"]])
    robot = symkin.load("planar2r")
    names = {sp.Symbol(str(s)): s for s in list(robot.q) + list(robot.parameters)}
    assert sp.simplify(M.xreplace(names) - robot.mass_matrix()) == sp.zeros(2, 2)
    assert any(e["name"] == "detJ" and e["expr"] == "a1*a2*sin(q2)" for e in data["equations"])


def test_result_renders_in_jupyter():
    from symkin.report.derivation import Options, derive
    result = derive(symkin.load("planar2r"), ["M", "T"], Options())
    md = result._repr_markdown_()
    assert md.startswith("# planar2r") and "$$" in md
    tex = result._repr_latex_()
    assert r"\documentclass" not in tex and r"\begin{bmatrix}" in tex
    doc, notation = result                                     # still unpacks as before
    assert doc is result.document and str(result) == result.text()


def test_progress_is_one_line_on_stderr_per_slow_section(capsys):
    from symkin.commands.progress import Progress
    stream = io.StringIO()
    p = Progress(stream, threshold=0.05)
    with p("M(q)"):                       # a slow section: it ends only once its line has started
        for _ in range(6000):
            if stream.getvalue():
                break
            time.sleep(0.01)
    with p("g(q)"):
        pass                                                   # quick: nothing
    line = stream.getvalue()
    assert re.fullmatch(r"deriving M\(q\) … \d+\.\d s\n", line), line
    assert main(["derive", "planar2r", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "deriving" not in out


# ----------------------------------------------------------------------------- the engine
def test_trig_engine_is_exact_and_finds_the_textbook_angles():
    from symkin.printing.trigpoly import TrigAlgebra
    q = sp.symbols("q1:5", real=True)
    c, s = sp.cos, sp.sin
    rng = random.Random(3)
    for _ in range(20):                   # random trigonometric polynomials: expand + collapse is exact
        terms = []
        for _ in range(6):
            t = rng.choice([1, -2, sp.Rational(1, 3), 0.7])
            for _ in range(rng.randint(1, 4)):
                t *= rng.choice([c, s])(rng.choice([q[0], q[1], q[2], q[1] + q[2], q[0] - q[3], 2 * q[3]]))
            terms.append(t)
        e = sp.Add(*terms)
        alg = TrigAlgebra(list(q))
        out = alg.to_expr(alg.collapse(alg.expand(e)))
        point = {x: rng.uniform(-3, 3) for x in q}
        assert abs(float((out - e).xreplace(point))) < 1e-12
    alg = TrigAlgebra(list(q), angles=[(0,), (0, 1), (2,), (3,)])       # absolute angle q1 + q2
    square = sp.expand((c(q[0]) * c(q[1]) - s(q[0]) * s(q[1])) ** 2 * c(q[2]))
    assert alg.to_expr(alg.collapse(alg.expand(square))) == c(q[0] + q[1]) ** 2 * c(q[2])
    plain = TrigAlgebra(list(q))                                        # c_23 c_3 + s_23 s_3 = c_2
    assert plain.to_expr(plain.collapse(plain.expand(c(q[1] + q[2]) * c(q[2]) + s(q[1] + q[2]) * s(q[2])))) == c(q[1])
    assert plain.canonical(plain.expand(c(q[0]) ** 2 + s(q[0]) ** 2 - 1)) == {}


def test_spherical_wrists_are_found():
    from symkin.kinematics.wrist import spherical_wrist
    assert spherical_wrist(symkin.load("puma560")) == (3, 4)
    assert spherical_wrist(symkin.load("stanford")) == (3, 3)
    assert spherical_wrist(symkin.load("ur5")) is None
    assert spherical_wrist(symkin.load("planar3r")) is None


# ----------------------------------------------------------------------------- 6 DoF on a slide (issue 28, part 3)
def _terms_of_line(rhs):
    """The top-level terms of a printed sum (``K_1 + K_2 c_2² - K_3 c_2 s_2``), signs dropped."""
    out, depth, cur = [], 0, ""
    for i, ch in enumerate(rhs):
        depth += ch in "([" and 1 or ch in ")]" and -1 or 0
        if depth == 0 and ch in "+-" and rhs[i - 1: i] == " " and rhs[i + 1: i + 2] == " ":
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    out.append(cur.strip())
    return [t for t in out if t]


def _printed_elements(text, name):
    """``{M_11: 'K_1 + ...'}`` from the text (continuation lines joined)."""
    out, key = {}, None
    for line in text.splitlines():
        m = re.match(rf"^({name}_\d+) = (.*)$", line)
        if m:
            key = m.group(1)
            out[key] = m.group(2)
        elif key and line.startswith(" " * 7) and line.strip():
            out[key] += " " + line.strip()
        else:
            key = None
    return out


@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_dynamics_read_well_at_6_dof(documents, name):
    """No printed coefficient of M, C or g mixes a float with a length (every float in a sum is a
    named constant), no named constant is 0, and the terms of every M_ij come in one order: by the joints
    their factors hold (c_23: joints 2 and 3), then by degree -- checked on the printed text."""
    docs = documents(name)
    data = json.loads(docs["json"])
    for key in ("M", "g", "C"):
        raw = data["quantities"].get(key)
        if raw is None:
            continue
        cells = [x for row in raw for x in (row if isinstance(row, list) else [row])]
        for cell in cells:               # a constant element (M_66 = 0.194105) is a number, mixing nothing
            e = sp.sympify(cell)
            assert e.is_number or not e.atoms(sp.Float), (name, key, cell)
    for c in data["constants"]:
        assert abs(c["value"]) > 1e-9, (name, c)
    assert not re.search(r"^K_\d+ = .* = 0$", docs["text"], re.M)
    joint = re.compile(r"\b[cs]_(\d+)(²|³)?")
    elements = _printed_elements(docs["text"], "M")
    assert len(elements) >= 10
    for element, rhs in elements.items():
        keys = []
        for term in _terms_of_line(rhs):
            factors = joint.findall(term)
            joints = tuple(sorted({int(d) for f, _ in factors for d in f}))
            degree = sum(1 + (e == "²") + 2 * (e == "³") for _, e in factors)
            keys.append((joints, degree))
        assert keys == sorted(keys), (name, element, rhs)


def test_ur5_leaves_out_the_constants_that_vanish(documents):
    """The UR5's centres of mass make some combinations 0 at the spec's values (K_24 = −1.8433 d_6 +
    0.151704 with d_6 = 0.0823): their terms are gone from M and g, said once, and what is printed
    still equals symkin's numeric M and g to 1e-12 at seeded states."""
    docs = documents("ur5")
    data = json.loads(docs["json"])
    assert data["vanished"] and "are 0 at the spec's parameter values" in docs["text"]
    values = {sp.Symbol(k): v["value"] for k, v in data["symbols"].items() if v["kind"] == "parameter"}
    for v in data["vanished"]:
        assert abs(float(sp.sympify(v).xreplace(values))) < 1e-12
    robot = symkin.load("ur5")
    fn = _as_numbers(data, robot)
    M, g = robot.numeric("M"), robot.numeric("g")
    rng = np.random.default_rng(28)
    for _ in range(3):
        q = rng.uniform(-3.0, 3.0, robot.n)
        for key, f in (("M", M), ("g", g)):
            expected = np.array(f(q), dtype=float).reshape(-1)
            got = np.array(fn(key)(*q), dtype=float).reshape(-1)
            assert np.max(np.abs(got - expected)) <= 1e-12 * max(1.0, np.max(np.abs(expected))), key


def test_friction_prints_sgn_for_moving_joints(documents):
    """The Puma's asymmetric Coulomb friction: sgn(q̇), no |sign(q̇)| (1 for a moving joint), the
    same order in every τ_f,k (viscous, Coulomb, constant); it equals the model at nonzero rates."""
    docs = documents("puma560")
    text = docs["text"]
    assert "sgn(q̇_1)" in text and "Abs(" not in text and "sign(" not in text
    assert r"\operatorname{sgn}" in docs["latex"]
    rows = re.findall(r"[⎡⎢⎣] (\S+ q̇_(\d) [+-] \S+ sgn\(q̇_(\d)\) [+-] \S+) +[⎤⎥⎦]", text)
    assert len(rows) == 6 and all(a == b for _, a, b in rows)
    data = json.loads(docs["json"])
    fr = next(e["expr"] for e in data["equations"] if e["name"] == "friction")
    robot = symkin.load("puma560")
    qd = [0.3, -0.7, 1.1, -0.2, 0.5, -1.4]
    at = {sp.Symbol(str(s)): v for s, v in zip(robot.qd, qd)}
    got = [float(x.xreplace(at)) for x in sp.Matrix(sp.sympify(fr))]
    expected = [float(sp.sympify(x).xreplace(dict(zip(robot.qd, qd)))) for x in robot.friction_torque(numeric=True)]
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_numeric_terms_by_decreasing_magnitude():
    """--numeric: the dominant 1.60186 c_2² of the Puma's M_11 comes first after the constant."""
    from symkin.report.derivation import Options, derive
    robot = symkin.load("puma560")
    text = derive(robot, ["M"], Options(numeric=True)).text()
    rhs = _printed_elements(text, "M")["M_11"]
    mags = [abs(float(re.match(r"-?\s*([\d.e-]+)", t).group(1))) for t in _terms_of_line(rhs)]
    assert mags == sorted(mags, reverse=True) and rhs.startswith("2.16522 + 1.60186 c_2²")
