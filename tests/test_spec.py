"""The YAML spec: safe expressions and one clear error per kind of bad input."""
import json
import os

import pytest
import sympy as sp

import symkin
from symkin.cli import main
from symkin.io.expr import SpecError, parse_value
from symkin.io.spec import load_spec_text

GOOD = """
name: arm
convention: dh
parameters: {a1: 1.0, m1: null}
joints:
  - name: q1
    type: revolute
    a: a1
    alpha: 0
    d: 0
    theta: 0
    limits: [-pi, pi]
    link: {mass: m1, com: [-a1/2, 0, 0], inertia: [0, 0, m1*a1**2/12, 0, 0, 0]}
"""


def test_expressions_parse_to_sympy():
    a1 = sp.Symbol("a1", real=True)
    assert parse_value("-a1/2 + sqrt(2)*cos(pi/4)", "f", {"a1": a1}) == -a1 / 2 + 1
    assert parse_value(3, "f", {}) == 3 and parse_value(0.5, "f", {}) == sp.Float(0.5)


@pytest.mark.parametrize("text, message", [
    ("__import__('os').system('touch /tmp/symkin_pwned')", "unknown name '__import__'"),
    ("os.system('x')", "unknown name 'os'"),
    ("a1.real", "attribute access is not allowed"),
    ("(lambda: 1)()", "lambda is not allowed"),
    ("[1, 2]", "list is not allowed"),
    ("'text'", "only numbers"),
    ("sin(1, 2)", "exactly one argument"),
    ("a1 ** 1000", "exponent too large"),
    ("1/0", "division by zero"),
    ("pi/(a1 - a1)", "division by zero"),
    ("a1 +", "cannot parse"),
    ("exp(1)", "unknown name 'exp'"),
    ("1e400", "not a finite number"),
    ("1e308 * 10", "out of the range of a double"),
    ("sqrt(-1)", "not a real number"),
])
def test_unsafe_or_bad_expressions_are_rejected(text, message):
    with pytest.raises(SpecError, match="joints\\[0\\]\\.a: .*" + message.replace("(", "\\(")):
        parse_value(text, "joints[0].a", {"a1": sp.Symbol("a1")})


def test_nothing_is_executed(tmp_path, capsys):
    flag = "/tmp/symkin_pwned"
    if os.path.exists(flag):
        os.remove(flag)
    spec = tmp_path / "evil.yaml"
    spec.write_text(GOOD.replace("a: a1", "a: \"__import__('os').system('touch /tmp/symkin_pwned')\""))
    assert main(["eval", str(spec), "fk", "--q", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: joints[0].a: unknown name '__import__'") and err.count("\n") == 1
    assert not os.path.exists(flag)


BAD = {
    "malformed YAML": ("name: [unclosed\n", "malformed YAML"),
    "missing DH field": (GOOD.replace("    alpha: 0\n", ""), "joints[0]: missing DH field 'alpha'"),
    "unknown joint type": (GOOD.replace("type: revolute", "type: cylindrical"), "joints[0].type: unknown joint type 'cylindrical'"),
    "zero axis": ("name: p\nconvention: poe\nhome: {xyz: [1, 0, 0]}\njoints:\n  - {name: t1, type: revolute, axis: [0, 0, 0], point: [0, 0, 0]}\n",
                  "joints[0].axis: zero axis"),
    "bad convention": (GOOD.replace("convention: dh", "convention: xyz"), "convention: 'xyz' is not one of"),
    "typo in a field": (GOOD.replace("    d: 0\n", "    d: 0\n    dd: 1\n"), "joints[0]: unknown field 'dd'"),
    "bad name": (GOOD.replace("name: arm", "name: my-arm"), "name: 'my-arm' is not an identifier"),
    "limits reversed": (GOOD.replace("[-pi, pi]", "[pi, -pi]"), "joints[0].limits: lower"),
    "no joints": ("name: x\nconvention: dh\njoints: []\n", "joints: expected a non-empty list"),
    "not a mapping": ("- 1\n- 2\n", "a robot spec is a YAML mapping"),
    "poe without home": ("name: p\nconvention: poe\njoints:\n  - {name: t1, type: revolute, axis: [0, 0, 1], point: [0, 0, 0]}\n",
                         "home: a poe spec needs"),
    "negative mass": (GOOD.replace("mass: m1", "mass: -1"), "joints[0].link.mass: negative mass"),
    "inertia not positive semi-definite": (GOOD.replace("inertia: [0, 0, m1*a1**2/12, 0, 0, 0]", "inertia: [1, 1, 1, 2, 0, 0]"),
                                           "joints[0].link.inertia: the inertia matrix is not positive semi-definite"),
    "asymmetric inertia": (GOOD.replace("inertia: [0, 0, m1*a1**2/12, 0, 0, 0]", "inertia: [[1, 2, 0], [0, 1, 0], [0, 0, 1]]"),
                           "must be symmetric"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_specs_give_one_error_line(case, tmp_path, capsys):
    text, message = BAD[case]
    spec = tmp_path / "robot.yaml"
    spec.write_text(text)
    rc = main(["eval", str(spec), "fk", "--q", "0", "--param", "m1=1"])
    out = capsys.readouterr()
    assert rc == 2
    assert out.err.startswith("error: ") and out.err.count("\n") == 1, out.err
    assert message in out.err
    assert "Traceback" not in out.err and out.out == ""


def test_non_unit_axis_is_normalised_with_a_warning():
    text = ("name: p\nconvention: poe\nhome: {xyz: [1, 0, 0]}\njoints:\n"
            "  - {name: t1, type: revolute, axis: [0, 0, 2], point: [0, 0, 0]}\n")
    with pytest.warns(UserWarning, match="not unit length"):
        r = load_spec_text(text)
    assert list(r.joints[0].axis) == [0, 0, 1]


def test_fixed_rows_fold_into_constants():
    text = """
name: f
convention: dh
joints:
  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0}
  - {name: fixed1, type: fixed, a: 0.5, alpha: 0, d: 0, theta: pi/2}
  - {name: q2, type: revolute, a: 1, alpha: 0, d: 0, theta: 0}
"""
    r = load_spec_text(text)
    assert r.n == 2 and r.joint_names == ["q1", "q2"]
    q1, q2 = r.q
    T = sp.simplify(r.forward_kinematics())
    # x = cos q1 + 0.5 cos(q1 + pi/2) + cos(q1 + pi/2 + q2)
    assert sp.simplify(T[0, 3] - (sp.cos(q1) - sp.sin(q1) / 2 - sp.sin(q1 + q2))) == 0


def test_symbolic_mass_needs_a_param(tmp_path, capsys):
    spec = tmp_path / "arm.yaml"
    spec.write_text(GOOD)
    assert main(["eval", str(spec), "fk", "--q", "0.3", "--json"]) == 0
    r = symkin.load(str(spec))
    assert r.free_parameters == [r.symbol("m1")] == [r.symbols["m1"]]
    assert r.free_parameters != [sp.Symbol("m1", real=True)]    # never found by its printed name
    if _has_dynamics():
        assert main(["eval", str(spec), "M", "--q", "0.3"]) == 2
        assert "parameter m1 has no value" in capsys.readouterr().err
        assert main(["eval", str(spec), "M", "--q", "0.3", "--param", "m1=2", "--json"]) == 0


def _has_dynamics():
    try:
        import symkin.dynamics  # noqa: F401
        return True
    except ImportError:
        return False


def test_builtin_names_and_unknown_robot(capsys):
    assert "planar2r" in symkin.builtin_names()
    assert main(["eval", "no_such_robot", "fk", "--q", "0"]) == 2
    err = capsys.readouterr().err
    assert "unknown robot 'no_such_robot'" in err and "planar2r" in err


def test_cli_prints_the_normalisation_warning(tmp_path, capsys):
    spec = tmp_path / "p.yaml"
    spec.write_text("name: p\nconvention: poe\nhome: {xyz: [1, 0, 0]}\njoints:\n"
                    "  - {name: t1, type: revolute, axis: [0, 0, 2], point: [0, 0, 0]}\n")
    assert main(["eval", str(spec), "fk", "--q", "0.1", "--json"]) == 0
    err = capsys.readouterr().err
    assert err == "warning: joints[0].axis: axis [0.0, 0.0, 2.0] is not unit length; normalised\n"


@pytest.mark.parametrize("a1, message", [
    ("1.0", "joint 'q1': sqrt(a1 - 2) is 1.0*I with a1 = 1, not a real finite number"),
    ("2.0", "joint 'q1': 1/(a1 - 2) is zoo with a1 = 2, not a real finite number"),
])
def test_parameter_values_that_make_a_constant_complex_or_infinite(tmp_path, capsys, a1, message):
    """The spec is fine symbolically; the values are not: an error naming the joint, not a crash."""
    expr = "sqrt(a1 - 2)" if a1 == "1.0" else "1/(a1 - 2)"
    spec = tmp_path / "x.yaml"
    spec.write_text("name: x\nconvention: dh\nparameters: {a1: null}\njoints:\n"
                    f"  - {{name: q1, type: revolute, a: '{expr}', alpha: 0, d: 0, theta: 0}}\n")
    for argv in (["eval", str(spec), "fk", "--q", "0", "--param", f"a1={a1}"],
                 ["export", str(spec), "--out", str(tmp_path / "out"), "--param", f"a1={a1}"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "out").exists()
    assert main(["eval", str(spec), "fk", "--q", "0", "--param", "a1=inf"]) == 2
    assert "--param 'a1=inf': the value must be finite" in capsys.readouterr().err
    assert main(["eval", str(spec), "fk", "--q", "0", "--param", "a1=6", "--json"]) == 0
    value = json.loads(capsys.readouterr().out)["value"]
    assert value[0][3] == pytest.approx(2.0 if a1 == "1.0" else 0.25)
