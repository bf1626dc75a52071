"""The naming rules (symkin/names.py): robot names every backend accepts, names of generated code that
shadow nothing, reserved names and clashes -- each bad name one ``error:`` line naming the clash."""
import json
import sys

import numpy as np
import pytest

import symkin
from symkin.names import check_export_name, export_name_problem, sanitize_robot_name
from tests.robot_data import urdf
from helpers import run, one_error  # noqa: E402

LINK = ('<inertial><origin xyz="0.1 0 0"/><mass value="1.5"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>')


def two_link_urdf(robot_name, joints=("j1", "j2")):
    links = "".join(f'<link name="l{k}">{LINK if k else ""}</link>' for k in range(len(joints) + 1))
    js = "".join(f'<joint name="{j}" type="revolute"><parent link="l{k}"/><child link="l{k + 1}"/>'
                 f'<origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>'
                 f'<limit lower="-2" upper="2" effort="5" velocity="3"/></joint>' for k, j in enumerate(joints))
    return f'<robot name="{robot_name}">{links}{js}</robot>'


SPEC = """name: {name}
convention: dh
joints:
  - {{name: q1, type: revolute, a: 0.3, alpha: 0, d: 0, theta: 0,
      link: {{mass: 1, com: [-0.15, 0, 0], inertia: [0, 0, 0.01, 0, 0, 0]}}}}
  - {{name: q2, type: revolute, a: 0.2, alpha: 0, d: 0, theta: 0,
      link: {{mass: 0.5, com: [-0.1, 0, 0], inertia: [0, 0, 0.005, 0, 0, 0]}}}}
"""


def test_double_pendulum_of_example_robot_data_evaluates_and_exports(capsys, tmp_path):
    """Its robot name '2dof_planar' made CasADi refuse '_2dof_planar_M'; M must match Pinocchio."""
    import pinocchio as pin
    path = urdf("double_pendulum_description/urdf/double_pendulum.urdf")
    rc, out, err = run(capsys, "eval", str(path), "M", "--q", "0.3,-0.7", "--json")
    assert rc == 0 and err == "", err
    obj = json.loads(out)
    assert obj["robot"] == "robot_2dof_planar"
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    M_pin = pin.crba(model, data, np.array([0.3, -0.7]))
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    assert np.allclose(obj["value"], M_pin, rtol=1e-10, atol=1e-12)
    rc, out, err = run(capsys, "export", str(path), "--out", str(tmp_path / "dp"), "--no-build")
    assert rc == 0, err
    files = {p.name for p in (tmp_path / "dp").iterdir()}
    assert {"robot_2dof_planar.c", "robot_2dof_planar.py", "robot_2dof_planar_M.casadi"} <= files


@pytest.mark.parametrize("given, expected", [
    ("2dof_planar", "robot_2dof_planar"), ("_arm", "arm"), ("arm_", "arm"), ("a__b", "a_b"),
    ("my robot", "my_robot"), ("  x  y  ", "x_y"), ("___", "fallback"), ("ロボット", "fallback"),
    ("a-b.c", "a_b_c"), ("panda", "panda"), ("x" * 100, "x" * 64),
])
def test_sanitize_robot_name(given, expected):
    assert sanitize_robot_name(given, fallback="fallback") == expected


@pytest.mark.parametrize("urdf_name", ["_leading", "trailing_", "double__underscore", "with space",
                                       "3dof", "__", "  padded  "])
def test_urdf_robot_names_that_casadi_refused_evaluate_and_export(capsys, tmp_path, urdf_name):
    path = tmp_path / "arm.urdf"
    path.write_text(two_link_urdf(urdf_name))
    rc, out, err = run(capsys, "eval", str(path), "M", "--q", "0.1,0.2", "--json")
    assert rc == 0 and err == "", err
    name = json.loads(out)["robot"]
    assert name == sanitize_robot_name(urdf_name, "arm")
    rc, out, err = run(capsys, "export", str(path), "--out", str(tmp_path / "out"), "--no-build")
    assert rc == 0, err
    assert (tmp_path / "out" / f"{name}.h").is_file() and (tmp_path / "out" / f"{name}_fk.casadi").is_file()
    import casadi as ca
    f = ca.Function.load(str(tmp_path / "out" / f"{name}_M.casadi"))
    assert f.name() == f"{name}_M"


@pytest.mark.parametrize("spec_name", ["_leading", "trailing_", "double__underscore", "with space", "3dof"])
def test_spec_robot_names_outside_the_rule_are_one_error(capsys, tmp_path, spec_name):
    path = tmp_path / "arm.yaml"
    path.write_text(SPEC.format(name=json.dumps(spec_name)))
    for argv in (["eval", str(path), "M", "--q", "0.1,0.2"], ["export", str(path), "--out", str(tmp_path / "o"),
                                                              "--no-build"]):
        rc, out, err = run(capsys, *argv)
        assert rc == 2 and out == ""
        assert "name:" in one_error(err) and repr(spec_name) in err


def test_spec_robot_names_inside_the_rule_work(capsys, tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(SPEC.format(name="My_arm2"))
    rc, out, err = run(capsys, "export", str(path), "--out", str(tmp_path / "o"), "--no-build")
    assert rc == 0, err
    assert (tmp_path / "o" / "My_arm2.py").is_file()


@pytest.mark.parametrize("name, why", [
    ("numpy", "Python module"), ("sys", "Python module"), ("casadi", "Python module"), ("NumPy", "ignoring case"),
    ("json", "Python module"), ("yaml", "Python module"), ("class", "Python keyword"), ("match", "Python keyword"),
    ("int", "C keyword"), ("printf", "C standard library"), ("math", "C standard library"),
    ("m", "libm"), ("c", "libc"), ("_x", "robot name"), ("a__b", "robot name"), ("", "robot name"),
])
def test_export_names_that_would_shadow_or_clash_are_refused(capsys, tmp_path, name, why):
    assert why in export_name_problem(name)
    rc, out, err = run(capsys, "export", "planar2r", "--out", str(tmp_path / "o"), "--no-build", "--name", name)
    assert rc == 2 and why in one_error(err) and repr(name) in err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_builtin_names_are_valid_export_names():
    for name in symkin.builtin_names():
        assert check_export_name(name) == name


def test_an_export_in_a_folder_holding_a_previous_export_is_not_shadowing(tmp_path, monkeypatch):
    """The current directory is not an installed module: exporting next to an old NAME.py is fine."""
    (tmp_path / "ur5.py").write_text("# old export\n")
    monkeypatch.chdir(tmp_path)
    assert export_name_problem("ur5") is None


@pytest.mark.parametrize("where, field, name", [
    ("parameters", "parameters.pi", "pi"), ("parameters", "parameters.g", "g"),
    ("parameters", "parameters.t", "t"), ("parameters", "parameters.sin", "sin"),
    ("joint", "joints[1].name", "t"), ("joint", "joints[0].name", "sqrt"),
])
def test_reserved_names_are_errors_naming_the_field_and_the_reservation(capsys, tmp_path, where, field, name):
    text = SPEC.format(name="arm")
    if where == "parameters":
        text = text.replace("joints:", f"parameters: {{{name}: 1.0}}\njoints:")
    else:
        k = int(field[7])
        text = text.replace(f"name: q{k + 1},", f"name: {name},")
    path = tmp_path / "arm.yaml"
    path.write_text(text)
    rc, _, err = run(capsys, "eval", str(path), "fk", "--q", "0,0")
    assert rc == 2 and f"{field}: {name!r} is reserved" in one_error(err)


def test_a_joint_and_a_parameter_with_one_name_is_an_error_naming_both(capsys, tmp_path):
    text = SPEC.format(name="arm").replace("joints:", "parameters: {q2: 0.2}\njoints:")
    path = tmp_path / "arm.yaml"
    path.write_text(text)
    rc, _, err = run(capsys, "eval", str(path), "fk", "--q", "0,0")
    assert rc == 2 and "joints[1].name" in one_error(err) and "parameters.q2" in err


def test_two_joints_with_one_name_is_an_error_naming_both(capsys, tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(SPEC.format(name="arm").replace("name: q2,", "name: q1,"))
    rc, _, err = run(capsys, "eval", str(path), "fk", "--q", "0,0")
    assert rc == 2 and "joints[1].name: 'q1' is used twice: joints[0].name" in one_error(err)


@pytest.mark.parametrize("a, b", [("j 1", "j  1"), ("j1", "ｊ1"), ("elbow", "elbow\u2028"), ("j1", "j1\u200b ")])
def test_urdf_joints_that_print_alike_are_an_error_naming_both(capsys, tmp_path, a, b):
    path = tmp_path / "arm.urdf"
    path.write_text(two_link_urdf("arm", joints=(a, b)))
    rc, _, err = run(capsys, "eval", str(path), "fk", "--q", "0,0")
    assert rc == 2 and "prints like" in one_error(err)
    assert repr(a) in err and repr(b) in err


# ----------------------------------------------------------------------------- the trig shorthand (issue 24)

_SHORT_SPEC = """
name: arm
convention: dh
parameters: {{{p}: 0.5}}
joints:
  - {{name: q1, type: revolute, a: {p}, alpha: 0, d: 0, theta: 0}}
  - {{name: q2, type: revolute, a: 1, alpha: 0, d: 0, theta: 0}}
"""


@pytest.mark.parametrize("name, shown, meaning", [("c_1", "c_1", "cos q_1"), ("s12", "s_12", "sin(q_1 + q_2)"),
                                                  ("c_23", "c_23", "cos(q_2 + q_3)"), ("s_1", "s_1", "sin q_1"),
                                                  ("c12", "c_12", "cos(q_1 + q_2)"), ("c1_2", "c_12", "cos(q_1 + q_2)")])
def test_parameters_that_print_like_the_shorthand_are_an_error_naming_both(name, shown, meaning):
    """``derive`` printed a parameter c_1 exactly like c_1 = cos q_1 (and s12 like sin(q1 + q2))."""
    from symkin.errors import SpecError
    from symkin.io.spec import load_spec_text
    with pytest.raises(SpecError) as info:
        load_spec_text(_SHORT_SPEC.format(p=name))
    msg = str(info.value)
    assert f"parameters.{name}: parameter {name!r} prints as {shown}" in msg and meaning in msg


@pytest.mark.parametrize("name", ["lc1", "C1", "cc1", "c_x", "c", "sa1", "c1a"])
def test_names_near_the_shorthand_are_fine(name):
    from symkin.io.spec import load_spec_text
    load_spec_text(_SHORT_SPEC.format(p=name))


def test_the_module_lookup_of_an_export_name_agrees_with_pkgutil(tmp_path, monkeypatch):
    """``is_python_module`` examines only the entries named like the export; ``pkgutil.iter_modules``
    (every installed module) is the oracle: packages with and without ``__init__``, module files,
    extension modules, dotted folders and data files, in a folder of ``sys.path``, and a seeded sample
    of what is installed."""
    import pkgutil
    import random
    import sysconfig
    from symkin.names import is_python_module
    site = tmp_path / "site"
    (site / "Pkg_ok").mkdir(parents=True)
    (site / "Pkg_ok" / "__init__.py").write_text("")
    (site / "nopkg").mkdir()
    (site / "nopkg" / "mod.py").write_text("")
    (site / "dotted.dir").mkdir()
    (site / "dotted.dir" / "__init__.py").write_text("")
    (site / "Flat_mod.py").write_text("")
    (site / f"ext_mod{sysconfig.get_config_var('EXT_SUFFIX')}").write_text("")
    (site / "compiled_only.pyc").write_text("")
    (site / "data_file.txt").write_text("")
    (site / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.chdir(tmp_path)
    listed = {m.name.lower() for m in pkgutil.iter_modules([str(site)])}
    installed = {m.name.lower() for m in pkgutil.iter_modules([p for p in sys.path if p and p != str(tmp_path)])}
    for name in ["pkg_ok", "PKG_OK", "nopkg", "dotted", "dotted.dir", "flat_mod", "Flat_Mod", "ext_mod",
                 "compiled_only", "data_file", "__init__", "pkg", "flat", "mod"]:
        assert is_python_module(name) == (name.lower() in listed or name.lower() in installed
                                          or name.lower() in {m.lower() for m in sys.stdlib_module_names}), name
    sample = random.Random(5).sample(sorted(installed), min(25, len(installed)))
    for name in sample:
        assert is_python_module(name) and is_python_module(name.upper()), name
    assert not is_python_module("no_such_module_xq7")


def _two_tip_urdf(a, b):
    inertial = '<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>'
    lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return (f'<robot name="two"><link name="base"/><link name="{a}">{inertial}</link><link name="{b}">{inertial}</link>'
            f'<joint name="j1" type="revolute"><parent link="base"/><child link="{a}"/><origin xyz="0.1 0 0"/>'
            f'<axis xyz="0 0 1"/>{lim}</joint><joint name="j2" type="revolute"><parent link="base"/>'
            f'<child link="{b}"/><origin xyz="0 0.3 0"/><axis xyz="0 1 0"/>{lim}</joint></robot>')


def test_link_names_with_double_underscores_evaluate_and_export(capsys, tmp_path):
    """example-robot-data's Iris, Borinot and Hextilt name links ``iris__base_link`` (``__``, ``/``): their
    ``fk``/``jacobian`` functions were CasADi's 'Function name is not valid' (an internal error); the
    exported name has single underscores. Two tips whose names give one identifier are one error."""
    path = tmp_path / "two.urdf"
    path.write_text(_two_tip_urdf("iris__rotor_0", "iris__/imu_link"))
    rc, out, err = run(capsys, "eval", str(path), "fk", "--q", "0.3,0.2", "--link", "iris__/imu_link", "--json")
    assert rc == 0, err
    T = np.asarray(json.loads(out)["value"], dtype=float)
    assert np.allclose(T[:3, 3], [0, 0.3, 0]) and np.isclose(T[0, 0], np.cos(0.2))
    rc, out, err = run(capsys, "export", str(path), "--out", str(tmp_path / "out"), "--no-build")
    assert rc == 0, err
    assert {"two_fk_iris_rotor_0.casadi", "two_fk_iris_imu_link.casadi"} <= {p.name for p in (tmp_path / "out").iterdir()}
    path.write_text(_two_tip_urdf("a_b", "a__b"))
    rc, out, err = run(capsys, "export", str(path), "--out", str(tmp_path / "clash"), "--no-build")
    assert rc == 2 and "tips 'a_b' and 'a__b'" in one_error(err) and "two_fk_a_b" in err
