"""Numbers mean what they look like (issue 24): YAML specs read numbers as YAML 1.2 does, URDF and
MJCF attributes as urdfdom does, and exact rationals are bounded by their digits.

The oracles are the YAML 1.2.2 core schema (https://yaml.org/spec/1.2.2/#103-core-schema: ``010``
is the integer 10; ``1:30``, ``1_0``, ``0x1F``, ``0b11`` are not numbers there) and urdfdom's
``strToDouble`` (``std::istream >> double`` in the classic locale: ASCII digits, ``.``, an exponent).
"""
from __future__ import annotations

import pytest
import sympy as sp

from symkin.cli import main
from symkin.io.expr import SpecError, parse_value, read_decimal
from symkin.io.spec import load_spec_text
from symkin.io.urdf import load_urdf_text
from symkin.yamlsafe import load_yaml

SPEC = """
name: arm
convention: dh
parameters: {{a1: {a1}}}
joints:
  - {{name: q1, type: revolute, a: a1, alpha: 0, d: 0, theta: 0}}
"""


def a1_of(value: str):
    robot = load_spec_text(SPEC.format(a1=value))
    return {str(k): v for k, v in robot.parameter_values.items()}["a1"]


@pytest.mark.parametrize("text, value", [("010", 10), ("'010'", 10), ("-010", -10), ("1e3", 1000),
                                         ("+12", 12), ("0.5", 0.5), ("00.5", 0.5)])
def test_yaml_numbers_are_yaml_1_2(text, value):
    """PyYAML (YAML 1.1) reads an unquoted 010 as octal 8; YAML 1.2 and symkin as 10, quoted or not."""
    assert float(a1_of(text)) == value


@pytest.mark.parametrize("text", ["1:30", "1_0", "0x1F", "0b11", "0o17", "'1:30'", "'0x1F'"])
def test_yaml_1_1_number_forms_are_refused_naming_the_field(text):
    """1:30 read as 90, 1_0 as 10, 0x1F as 31, 0b11 as 3 before (YAML 1.1's forms)."""
    with pytest.raises(SpecError, match=r"parameters\.a1|a1"):
        a1_of(text)


def test_the_yaml_reader_resolves_only_yaml_1_2_numbers():
    data = load_yaml("a: 010\nb: 1:30\nc: 1_0\nd: 0x1F\ne: 0b11\nf: 1e3\ng: -.5\nh: 1.\n")
    assert data == {"a": 10, "b": "1:30", "c": "1_0", "d": "0x1F", "e": "0b11", "f": 1000.0, "g": -0.5, "h": 1.0}


def test_the_cli_gives_one_error_line(tmp_path, capsys):
    spec = tmp_path / "arm.yaml"
    spec.write_text(SPEC.format(a1="1:30"))
    assert main(["eval", str(spec), "fk", "--q", "0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "1:30" in err[0] and "a1" in err[0]


# ---------------------------------------------------------------------------------------------
# URDF / MJCF attributes: urdfdom's grammar

URDF = """<robot name="r"><link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="{xyz}" rpy="0 0 0"/>
<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize("token", ["1_0", "\uff11", "\u0661", "0x1", "1,5", "inf", "nan", "1e", "--1"])
def test_urdf_numbers_follow_urdfdom(token):
    """Python's float() reads 1_0 as 10 and the fullwidth/Arabic-Indic digits as 1; urdfdom refuses."""
    with pytest.raises(SpecError) as info:
        load_urdf_text(URDF.format(xyz=f"{token} 0 0"))
    msg = str(info.value)
    assert "joint 'j'" in msg and "xyz" in msg and "\n" not in msg


@pytest.mark.parametrize("token, value", [("10", 10), ("+1.5", 1.5), ("-.5", -0.5), ("1.", 1), ("2e-3", 0.002),
                                          ("1E+2", 100), ("007", 7)])
def test_urdf_decimal_numbers_are_read(token, value):
    assert read_decimal(token, "x") == value
    robot = load_urdf_text(URDF.format(xyz=f"{token} 0 0"))
    assert float(robot.joints[0].pre[0, 3]) == pytest.approx(value)


def test_urdf_huge_axis_is_normalised():
    """sqrt(1e200**2) overflowed to inf before: the axis became 0 and then NaN."""
    text = URDF.format(xyz="0 0 0").replace('<axis xyz="0 0 1"/>', '<axis xyz="1e200 0 0"/>')
    with pytest.warns(Warning, match="not unit length"):
        robot = load_urdf_text(text)
    assert [float(x) for x in robot.joints[0].twist[3:, 0]] == [1.0, 0.0, 0.0]


MJCF = """<mujoco model="m"><worldbody><body name="b" pos="0 0 1">
<joint name="j" type="hinge" axis="{axis}"/><geom type="sphere" size="0.1" mass="1"/></body></worldbody></mujoco>"""


@pytest.mark.parametrize("axis, words", [("1e200 0 0", ["axis", "overflows"]), ("0x1 0 0", ["axis", "'0x1'"]),
                                         ("inf 0 0", ["axis", "finite"])])
def test_mjcf_numbers_one_error_line(tmp_path, capsys, axis, words):
    """axis="1e200 0 0" was an internal error ('nan is not a finite number') after MuJoCo's raw warning;
    MuJoCo's strtod reads 0x1 as 1 and inf as infinity."""
    pytest.importorskip("mujoco")
    path = tmp_path / "m.xml"
    path.write_text(MJCF.format(axis=axis))
    assert main(["eval", str(path), "fk", "--q", "0.1"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "<joint name='j'>" in err[0], err
    assert all(w in err[0] for w in words)
    assert "WARNING" not in captured.out


# ---------------------------------------------------------------------------------------------
# exact rationals: bounded by digits

def test_tiny_rationals_are_numbers_not_internal_errors():
    """1/7**400 (about 1e-338) raised OverflowError in the magnitude check (float * a 338-digit int)."""
    value = parse_value("1/7**100/7**100/7**100/7**100", "f", {})
    assert value == sp.Rational(1, 7 ** 400)


@pytest.mark.parametrize("text", ["(1+1/10**100)**100", "((((1+1/10**100)**100)**100)**100)**100"])
def test_rationals_with_too_many_digits_are_refused(text):
    """(1 + 1e-100)**100 has 10,001 digits in its numerator and denominator: refused at once."""
    with pytest.raises(SpecError, match="f: an exact number with more than 400 digits"):
        parse_value(text, "f", {})


def test_mjcf_numbers_of_an_included_file(tmp_path, capsys):
    """The same check reaches a file the model <include>s (MuJoCo printed its raw warning line, then
    symkin an internal error)."""
    pytest.importorskip("mujoco")
    (tmp_path / "main.xml").write_text('<mujoco model="m"><worldbody><include file="arm.xml"/></worldbody></mujoco>')
    (tmp_path / "arm.xml").write_text('<mujoco><body name="b" pos="0 0 1"><joint name="j" type="hinge" '
                                      'axis="1e200 0 0"/><geom type="sphere" size="0.1" mass="1"/></body></mujoco>')
    assert main(["eval", str(tmp_path / "main.xml"), "fk", "--q", "0.1"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: arm.xml: <joint name='j'> axis") and "WARNING" not in captured.out


# ------------------------------------------------------------------------ streamed logs (identify, eval --input)

BAD_CELLS = ["1_0", "0x1F", "inf", "-nan", "1:30", "\uff11", "\u0661", "1e", "", "1e400"]


@pytest.fixture(scope="module")
def log_lines():
    """A 40-row planar2r log (t, q, qd, qdd, tau columns; the values need not be consistent to be read)."""
    import numpy as np
    rng = np.random.default_rng(24)
    head = "t," + ",".join(f"{k}_{i}" for k in ("q", "qd", "qdd", "tau") for i in (1, 2))
    rows = [",".join([f"{0.01 * r:.2f}"] + [f"{x:.6f}" for x in rng.normal(size=8)]) for r in range(40)]
    return [head] + rows


def _bad_log(tmp_path, lines, cell, row=17):
    """The log with data row ``row`` (1-based; line row + 1), column q_2, replaced by ``cell``."""
    lines = list(lines)
    cells = lines[row].split(",")
    cells[2] = cell
    lines[row] = ",".join(cells)
    path = tmp_path / "log.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


COMMANDS = {"identify": lambda p, out: ["identify", "planar2r", str(p), "--chunk-rows", "16", "--method", "ls"],
            "eval --input": lambda p, out: ["eval", "planar2r", "tau", "--input", str(p), "--out", str(out)]}


CASES = ([(cell, "eval --input") for cell in BAD_CELLS]           # eval and identify read through one reader:
         + [(cell, "identify") for cell in ("1_0", "nan", "1:30")])   # every cell once, identify on three


@pytest.mark.parametrize("arrow", [True, False], ids=["pyarrow", "csv-module"])
@pytest.mark.parametrize("cell, command", CASES, ids=[f"{c!r}-{k}" for c, k in CASES])
def test_a_streamed_log_follows_the_number_grammar(tmp_path, capsys, monkeypatch, log_lines, cell, command, arrow):
    """``1_0`` (10 to Python's float()), ``0x1F``, ``inf``, ``nan``, ``1:30``, fullwidth and Arabic-Indic
    digits, a bare exponent and an empty cell: one error line naming the file, the row and the column,
    exit 2, nothing written; with pyarrow's reader and with Python's csv module (pyarrow absent)."""
    if arrow:
        pytest.importorskip("pyarrow.csv")
    else:
        import sys
        monkeypatch.setitem(sys.modules, "pyarrow.csv", None)       # import fails: the csv module reads
    path = _bad_log(tmp_path, log_lines, cell)
    out = tmp_path / "values.csv"
    rc = main(COMMANDS[command](path, out))
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and err.count("\n") == 1 and "internal error" not in err, err
    assert f"{path} row 17 (line 18), column q_2" in err, err
    assert ("finite" in err) == ("inf" in cell or "nan" in cell) and ("range of a double" in err) == (cell == "1e400"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv"]


def test_a_good_log_with_every_decimal_form_is_read(tmp_path, log_lines):
    """``+1``, ``.5``, ``5.``, ``2E-3`` and spaces around a value are numbers (urdfdom reads them too)."""
    from symkin import batch
    import symkin
    r = symkin.load("planar2r")
    forms = ["+1", ".5", "5.", "2E-3", " 0.25 "]
    fk = r.numeric("fk")
    for k, form in enumerate(forms):
        (tmp_path / str(k)).mkdir()
        T = batch.evaluate(r, "fk", str(_bad_log(tmp_path / str(k), log_lines, form)))
        assert T.shape == (40, 4, 4)
        assert abs(T[16] - fk([float(log_lines[17].split(",")[1]), float(form)])).max() < 1e-12


def test_pyarrow_reads_no_finite_number_outside_the_grammar():
    """The streamed reader's fast path trusts pyarrow's parser to refuse what the grammar refuses,
    except spellings of infinity and NaN (which are then refused as not finite): checked here on the
    forms Python, C and other tools read as numbers."""
    import math
    pa = pytest.importorskip("pyarrow")
    import pyarrow.compute as pac
    from symkin.identification.data import NUMBER
    forms = ["1_0", "0x1F", "0X1p3", "1:30", "\uff11", "\u0661\u0662", "1e", "e5", ".", "+", "-", "", "1.2.3",
             "1e5.5", "--1", "+-1", "1d5", "0b11", "0o7", "1f", "1.5f", "1,5", ".e3", "1ee5", "\u00a01",
             "1\u2009", "nan(1)", "inF", "Infinity", "-nan", "1e400"]
    for text in forms:
        try:
            v = pac.cast(pa.array([text.strip()]), pa.float64())[0].as_py()
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            continue
        assert NUMBER.fullmatch(text.strip()) or not math.isfinite(v), (text, v)
