"""Adversarial inputs to the loaders: each is one ``error:`` line, fast, before anything is built.

Expressions that would hang SymPy or exhaust the stack, YAML alias bombs and duplicate keys, values
that are only non-physical once the parameters are substituted (in every loader, and through
``--param`` / ``with_parameters``), overflow, and transforms that are not rigid.

The CPU-time bound (2 s of process time per case) is a guard against hangs, not a speed measurement:
before these fixes the cases ran for minutes.
"""
from __future__ import annotations

import json
import time
import warnings

import numpy as np
import pytest

import symkin
from symkin.cli import main
from symkin.errors import SpecError, SpecWarning
from symkin.io.expr import parse_value
from symkin.io.spec import load_spec_text
from symkin.io.urdf import load_urdf_text

CPU_BOUND = 2.0


def run(capsys, *argv):
    t0 = time.process_time()
    rc = main(list(argv))
    cpu = time.process_time() - t0
    out = capsys.readouterr()
    return rc, out.out, out.err, cpu


def one_error(err):
    assert err.startswith("error: ") and err.count("\n") == 1 and "internal error" not in err, err
    return err


ARM = """name: arm
convention: dh
parameters: {params}
joints:
  - name: q1
    type: revolute
    a: {a}
    alpha: 0
    d: 0
    theta: 0
    link: {{mass: {mass}, com: [-0.15, 0, 0], inertia: {inertia}}}
    motor: {{inertia: {jm}, gear_ratio: {gear}}}
    friction: {{viscous: {fv}, coulomb: {fc}}}
  - {{name: q2, type: revolute, a: 0.2, alpha: 0, d: 0, theta: 0,
      link: {{mass: 0.5, com: [-0.1, 0, 0], inertia: [0.001, 0.001, 0.005, 0, 0, 0]}}}}
"""
DEFAULTS = dict(params="{}", a="0.3", mass="1.0", inertia="[0.001, 0.002, 0.003, 0, 0, 0]", jm="1e-4", gear="50",
                fv="0.1", fc="0.2")


def arm(**kw):
    return ARM.format(**dict(DEFAULTS, **kw))


def write(tmp_path, text, name="arm.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


# ----------------------------------------------------------------------------- expressions

DOS = {
    "tower of powers": "((((10**100)**100)**100)**100)**100",
    "sin of a tower": "sin(((10**100)**100)**100)",
    "1990 unary minus": "-" * 1990 + "1",
    "999-term sum": "+".join(["1"] * 999),
    "5001-digit integer": "1" * 5001,
    "401-digit integer": "1" * 401,
    "power of a power of a parameter": "(a1**100)**100",
    "expansion of a power of a sum": "(a1 + a2 + a3 + a4 + a5)**100",
    "nested parentheses": "(" * 300 + "1" + ")" * 300,
    "a long product of sums": "*".join(f"(a{k % 5 + 1} + {k})" for k in range(40)),
}


@pytest.mark.parametrize("case", sorted(DOS))
def test_expressions_that_would_hang_or_overflow_are_one_error(capsys, tmp_path, case):
    params = "{a1: 1, a2: 2, a3: 3, a4: 4, a5: 5}"
    rc, out, err, cpu = run(capsys, "eval", write(tmp_path, arm(params=params, a=json.dumps(DOS[case]))),
                            "fk", "--q", "0,0", "--json")
    assert rc == 2 and out == "" and "joints[0].a" in one_error(err), err
    assert cpu < CPU_BOUND, cpu


@pytest.mark.parametrize("text, ok", [("1_0", False), ("0x10", False), ("1j", False), ("1e3", True), (".5", True)])
def test_numbers_in_expressions_are_decimal(text, ok):
    if ok:
        assert float(parse_value(text, "f", {})) == float(text)
    else:
        with pytest.raises(SpecError, match="not a decimal number"):
            parse_value(text, "f", {})


def test_yaml_integers_out_of_the_range_of_a_double(capsys, tmp_path):
    """``a: 1000...0`` (a YAML integer, no exponent) once reached the output as Infinity."""
    big = "1" + "0" * 400
    for text in (arm(a=big), arm(params="{L: " + big + "}", a="L"), arm(mass=big)):
        rc, out, err, _ = run(capsys, "eval", write(tmp_path, text), "M", "--q", "0,0", "--json")
        assert rc == 2 and out == "" and "range of a double" in one_error(err)
    rc, out, err, _ = run(capsys, "eval", write(tmp_path, arm(a="1" * 5000)), "M", "--q", "0,0")
    assert rc == 2 and "malformed YAML" in one_error(err)


# ----------------------------------------------------------------------------- YAML


def alias_bomb(levels=9, width=9):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for k in range(1, levels + 1):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]")
    return "\n".join(lines) + f"\nname: *a{levels}\nconvention: dh\njoints: []\n"


def test_a_yaml_alias_bomb_is_refused_before_anything_is_built(capsys, tmp_path):
    text = alias_bomb()
    assert len(text) < 1100
    rc, out, err, cpu = run(capsys, "eval", write(tmp_path, text), "fk", "--q", "0")
    assert rc == 2 and "expands to more than" in one_error(err) and cpu < CPU_BOUND


def test_yaml_anchors_and_aliases_of_modest_size_still_work():
    text = arm().replace("link: {mass: 1.0,", "link: &l {mass: 1.0,")
    text = text.replace("link: {mass: 0.5, com: [-0.1, 0, 0], inertia: [0.001, 0.001, 0.005, 0, 0, 0]}", "link: *l")
    r = load_spec_text(text)
    assert r.joints[1].link.mass == r.joints[0].link.mass == 1


@pytest.mark.parametrize("text, key", [
    (arm().replace("convention: dh", "convention: dh\nconvention: mdh"), "convention"),
    (arm().replace("    alpha: 0\n", "    alpha: 0\n    alpha: 1\n", 1), "alpha"),
    (arm(params="{a1: 1, a1: 2}"), "a1"),
])
def test_duplicate_yaml_keys_are_an_error_naming_the_key(capsys, tmp_path, text, key):
    rc, _, err, _ = run(capsys, "eval", write(tmp_path, text), "fk", "--q", "0,0")
    assert rc == 2 and f"duplicate key {key!r}" in one_error(err) and "line" in err


#: valid documents whose events differ in kind: flow and block, anchors, tags, multi-line and quoted scalars
YAML_DOCUMENTS = [
    "a: 010\nb: 1e3\nc: 0x1F\nd: .inf\ne: -.5\nf: 1_0\ng: 1:30\nh: ~\ni: 'it''s'\nj: \"\\u00e9\\t\"",
    "x: &p {m: 1.0, c: [0, 0, 0.1]}\ny: *p\nz: [*p, *p]\nw: !!str 12\nv: !!float 3",
    "text: |\n  two\n  lines\nfolded: >\n  one\n  line\nplain: a\n  b\n# comment\nempty: []\n",
    "? complex key\n: value\nlist:\n- - nested\n  - 2\n- {k: v}\n",
]


def test_libyaml_reads_what_pyyaml_reads_and_a_refused_text_gets_pyyamls_message():
    """load_yaml reads with libyaml's parser (when PyYAML has it) and PyYAML's composer and constructor;
    the reference is PyYAML's pure-Python parser with the same bounds (yamlsafe._BoundedLoader). Every
    built-in spec and a set of documents give equal data; a text libyaml refuses is read again by PyYAML, so
    the message names what was found (the tab); the bounds act in the libyaml path too."""
    from pathlib import Path

    from symkin.io import yamlsafe
    if yamlsafe.CParser is None:
        pytest.skip("this PyYAML has no libyaml: load_yaml is the pure-Python loader")
    assert yamlsafe.LOADER is yamlsafe._BoundedCLoader
    specs = sorted((Path(symkin.__file__).parent / "robots").glob("*.yaml"))
    assert len(specs) >= 10
    for text in [p.read_text(encoding="utf-8") for p in specs] + YAML_DOCUMENTS + [alias_bomb(levels=3, width=3)]:
        reference = yamlsafe._BoundedLoader(text).get_single_data()
        assert yamlsafe.load_yaml(text) == reference
        assert yamlsafe.LOADER(text).get_single_data() == reference          # libyaml's events
    with pytest.raises(SpecError, match=r"line 2, column 1: found character '\\t' that cannot start any token"):
        yamlsafe.load_yaml("a:\n\tb: 1", "f.yaml")
    with pytest.raises(SpecError, match="expands to more than"):
        yamlsafe.load_yaml(alias_bomb())
    with pytest.raises(yamlsafe._Refused, match="expands to more than"):
        yamlsafe.LOADER(alias_bomb()).get_single_data()
    with pytest.raises(yamlsafe._Refused, match="duplicate key 'a'"):
        yamlsafe.LOADER("a: 1\na: 2").get_single_data()


# ----------------------------------------------------------------------------- physical values


@pytest.mark.parametrize("kw, message", [
    (dict(params="{m1: -2}", mass="m1"), "the link mass must not be negative"),
    (dict(params="{i1: -50}", inertia="[i1, 0.002, 0.003, 0, 0, 0]"), "not positive semi-definite"),
    (dict(params="{b: -0.1}", fv="b"), "the viscous friction must not be negative"),
    (dict(fc="-0.2"), "the Coulomb friction must not be negative"),
    (dict(params="{r: 0}", gear="r"), "the gear ratio must not be 0"),
    (dict(jm="-1e-4"), "the motor inertia must not be negative"),
    (dict(inertia="[1e308, 1e307, 1e308, 1e308, 0, 0]"), "not positive semi-definite"),
])
def test_non_physical_values_after_substitution_are_errors(capsys, tmp_path, kw, message):
    rc, _, err, _ = run(capsys, "eval", write(tmp_path, arm(**kw)), "M", "--q", "0,0")
    assert rc == 2 and message in one_error(err) and ("joint 'q1'" in err or "joints[0]" in err)


@pytest.mark.parametrize("param, value, message", [
    ("m1", "-2", "the link mass must not be negative"), ("fv", "-1", "viscous friction must not be negative"),
    ("i1", "-50", "not positive semi-definite"), ("r", "0", "gear ratio must not be 0"),
])
def test_non_physical_values_through_param_and_with_parameters(capsys, tmp_path, param, value, message):
    text = arm(params="{m1: null, fv: null, i1: null, r: null}", mass="m1", fv="fv",
               inertia="[i1, 0.002, 0.003, 0, 0, 0]", gear="r")
    path = write(tmp_path, text)
    good = {"m1": "1", "fv": "0.1", "i1": "0.004", "r": "50"}
    good[param] = value
    argv = ["eval", path, "M", "--q", "0,0"] + [x for k, v in good.items() for x in ("--param", f"{k}={v}")]
    rc, _, err, _ = run(capsys, *argv)
    assert rc == 2 and message in one_error(err)
    r = symkin.load(path)
    with pytest.raises(SpecError, match=message):
        r.with_parameters({k: float(v) for k, v in good.items()})
    good[param] = {"m1": "1", "fv": "0.1", "i1": "0.004", "r": "50"}[param]
    assert r.with_parameters({k: float(v) for k, v in good.items()}).n == 2


def test_negative_gear_ratios_follow_the_robotics_toolbox():
    """A negative G (Corke's Puma 560) gives the motor's direction; the dynamics use G² J_m."""
    r = load_spec_text(arm(gear="-50"))
    M = r.numeric("M")([0.1, 0.2])
    assert M[0, 0] == pytest.approx(load_spec_text(arm(gear="50")).numeric("M")([0.1, 0.2])[0, 0], rel=1e-15)


def urdf_arm(inertial):
    return (f'<robot name="u"><link name="a"/><link name="b">{inertial}</link>'
            '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')


INERTIA = '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>'


@pytest.mark.parametrize("inertial, message", [
    (f'<inertial><mass value="-1"/>{INERTIA}</inertial>', "negative mass"),
    (f'<inertial><mass value="nan"/>{INERTIA}</inertial>', "not a finite number"),
    (f'<inertial><mass value="1e400"/>{INERTIA}</inertial>', "not a finite number"),
    (f'<inertial>{INERTIA}</inertial>', "missing <mass value=...>"),
    (f'<inertial><mass/>{INERTIA}</inertial>', "missing <mass value=...>"),
    ('<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="-1" ixy="0" ixz="0" iyz="0"/></inertial>',
     "not positive semi-definite"),
    ('<inertial><mass value="1"/><inertia ixx="1e308" iyy="1e307" izz="1e308" ixy="1e308" ixz="0" iyz="0"/>'
     '</inertial>', "not positive semi-definite"),
])
def test_urdf_mass_properties(capsys, tmp_path, inertial, message):
    rc, _, err, _ = run(capsys, "eval", write(tmp_path, urdf_arm(inertial), "u.urdf"), "M", "--q", "0.1")
    assert rc == 2 and message in one_error(err) and "link 'b'" in err


def test_urdf_without_inertial_has_zero_mass_and_missing_inertia_entries_read_as_zero():
    r = load_urdf_text(urdf_arm(""))
    assert r.joints[0].link.mass == 0
    r = load_urdf_text(urdf_arm('<inertial><mass value="2"/><inertia izz="0.5"/></inertial>'))
    assert r.joints[0].link.mass == 2 and float(r.joints[0].link.inertia[2, 2]) == 0.5
    assert float(r.joints[0].link.inertia[0, 0]) == 0


# ----------------------------------------------------------------------------- overflow at the output


def test_overflow_in_results_is_an_error_naming_the_quantity_never_infinity(capsys, tmp_path):
    path = write(tmp_path, arm(gear="1e200"))        # finite, but r² J_m overflows
    for quantity, extra in (("M", []), ("tau", ["--qd", "0,0", "--qdd", "1,0"])):
        rc, out, err, _ = run(capsys, "eval", path, quantity, "--q", "0.1,0.2", "--json", *extra)
        assert rc == 2 and out == "" and one_error(err).startswith(f"error: {quantity} is not finite")
    rc, out, err, _ = run(capsys, "check", path, "--json", "--samples", "2")
    assert "Infinity" not in out and "NaN" not in out
    if out:
        json.loads(out)


@pytest.mark.parametrize("qd", ["1e200,1e200", "1e308,0"])
def test_huge_velocities_are_an_error_naming_the_quantity(capsys, qd):
    rc, out, err, _ = run(capsys, "eval", "planar2r", "tau", "--q", "0,0", "--qd", qd, "--qdd", "0,0", "--json")
    assert rc == 2 and out == "" and one_error(err).startswith("error: tau is not finite")


# ----------------------------------------------------------------------------- transforms and axes


@pytest.mark.parametrize("base", [
    "{matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]}",
    "{matrix: [[c, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}",
    "{matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]]}",
])
def test_a_base_that_is_not_a_rigid_transform_is_an_error(capsys, tmp_path, base):
    text = arm(params="{c: 1.5}").replace("joints:", f"base: {base}\njoints:")
    rc, _, err, _ = run(capsys, "eval", write(tmp_path, text), "fk", "--q", "0,0")
    assert rc == 2 and "base" in one_error(err)


def test_a_symbolic_base_is_checked_once_its_parameter_has_a_value(capsys, tmp_path):
    text = arm(params="{c: null}").replace(
        "joints:", "base: {matrix: [[c, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}\ntool: "
                   "{matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}\njoints:")
    path = write(tmp_path, text)
    r = symkin.load(path)
    assert r.with_parameters({"c": 1.0}).n == 2
    rc, _, err, _ = run(capsys, "eval", path, "fk", "--q", "0,0", "--param", "c=2")
    assert rc == 2 and "base: not a rigid transform" in one_error(err) and "c = 2" in err


POE = """name: p
convention: poe
parameters: {params}
home: {{xyz: [1, 0, 0]}}
joints:
  - {{name: t1, type: revolute, axis: {axis}, point: [0, 0, 0]}}
"""


def test_a_poe_axis_through_a_parameter_is_normalised_and_zero_checked_like_a_literal(capsys, tmp_path):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        lit = load_spec_text(POE.format(params="{}", axis="[0, 0, 2]"))
        par = load_spec_text(POE.format(params="{k: 2}", axis="[0, 0, k]"))
    assert sum("not unit length" in str(x.message) for x in w if issubclass(x.category, SpecWarning)) == 2
    q = [0.7]
    assert np.allclose(par.numeric("fk")(q), lit.numeric("fk")(q), atol=1e-15)
    assert np.allclose(lit.numeric("fk")(q)[:2, 3], [np.cos(0.7), np.sin(0.7)], atol=1e-15)
    for params in ("{k: 0}", "{k: null}"):
        path = write(tmp_path, POE.format(params=params, axis="[0, 0, k]"), "p.yaml")
        extra = ["--param", "k=0"] if "null" in params else []
        rc, _, err, _ = run(capsys, "eval", path, "fk", "--q", "0.7", *extra)
        assert rc == 2 and "axis" in one_error(err) and "zero" in err
    sym = symkin.load(write(tmp_path, POE.format(params="{k: null}", axis="[0, 0, k]"), "p.yaml"))
    assert np.allclose(sym.with_parameters({"k": -3}).numeric("fk")(q)[:2, 3], [np.cos(0.7), -np.sin(0.7)])
