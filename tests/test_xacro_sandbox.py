"""A xacro file is a program: symkin expands it in a sandbox process (symkin/io/xacro_child.py) with an
empty environment, read access to its own folder (and --xacro-package folders) only, no commands, no
file writes, CPU/memory limits, and -- unless --trust-xacro -- plain ``${}`` expressions only.

Checked against the file system (a canary file a command would create, a secret file outside the
folder whose content must never appear) and against the child's own audit report of what it allowed.
Before the sandbox (xacro in symkin's process), the escapes below created the canary file."""
from __future__ import annotations

import os

import pytest
from hypothesis import given, seed, settings, HealthCheck
from hypothesis import strategies as st

from helpers import one_error, run

pytest.importorskip("xacro")

from symkin.errors import SpecError  # noqa: E402
from symkin.io.xacro_files import run_sandbox, sandbox_config, xacro_to_urdf  # noqa: E402

SECRET = "s3cr3t-7f2c9a"

ARM = """<?xml version="1.0"?>
<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro">
  {props}
  <link name="base"/>
  <link name="l1{suffix}"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1{suffix}"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.fixture
def place(tmp_path):
    """(robot folder, outside folder with a secret file, canary path a command would create)."""
    robot = tmp_path / "robot"
    outside = tmp_path / "outside"
    robot.mkdir()
    outside.mkdir()
    (outside / "secret.yaml").write_text(f"key: {SECRET}\n")
    return robot, outside, outside / "CANARY"


def _write(folder, suffix="", props="", name="arm.urdf.xacro"):
    path = folder / name
    path.write_text(ARM.format(suffix=suffix, props=props))
    return path


def _tree(root):
    return sorted((p, p.stat().st_size) for p in root.rglob("*"))


def _escape(canary):
    """The issue's escape, spelled so that xacro's own check (no names starting with __) passes."""
    return ("<xacro:property name=\"o\" value=\"${python.type.mro(python.type)[-1]}\"/>"
            "<xacro:property name=\"w\" value=\"${[c for c in python.vars(python.type)['__subclasses__'](o) "
            "if 'wrap_close' in python.str(c)][0]}\"/>"
            "<xacro:property name=\"g\" value=\"${python.vars(o)['__getattribute__'](python.vars(w)['__init__'], "
            "'__globals__')}\"/>", "${g['system']('touch " + str(canary) + "')}")


def test_a_plain_xacro_still_expands(place):
    robot, _, _ = place
    path = _write(robot, suffix="${2*3}", props='<xacro:property name="L" value="0.5"/>')
    assert 'name="l16"' in xacro_to_urdf(str(path))


def test_the_escape_through_the_object_model_runs_nothing(place, capsys):
    robot, outside, canary = place
    props, suffix = _escape(canary)
    path = _write(robot, suffix=suffix, props=props)
    before = _tree(outside.parent)
    rc, out, err = run(capsys, "eval", str(path), "fk", "--q", "0.1")
    assert rc == 2 and "sandbox refused" in one_error(err) and "--trust-xacro" in err
    rc, out, err = run(capsys, "eval", str(path), "fk", "--q", "0.1", "--trust-xacro")
    assert rc == 2 and "os.system" in one_error(err)
    assert not canary.exists() and _tree(outside.parent) == before


def test_load_yaml_and_env_and_eval_do_not_leak(place, capsys, monkeypatch):
    robot, outside, _ = place
    monkeypatch.setenv("SYMKIN_TEST_SECRET", SECRET)
    cases = [("${xacro.load_yaml('" + str(outside / "secret.yaml") + "')}", True),
             ("${xacro.load_yaml('../outside/secret.yaml')}", False),
             ("$(env SYMKIN_TEST_SECRET)", False),
             ("$(eval str(list(map(open, ['/etc/passwd']))))".replace(")))", "))"), True)]
    for suffix, both in cases:
        path = _write(robot, suffix=suffix)
        for trust in ([False, True] if both else [False]):
            with pytest.raises(SpecError) as exc:
                xacro_to_urdf(str(path), trust=trust)
            assert SECRET not in str(exc.value) and "root:" not in str(exc.value), (suffix, exc.value)
    path = _write(robot, suffix="$(optenv SYMKIN_TEST_SECRET nothing)")
    rc, out, err = run(capsys, "derive", str(path), "--fk", "--quiet")
    assert rc == 0 and SECRET not in out + err, err
    assert 'name="l1nothing"' in xacro_to_urdf(str(path))
    # opted in: the variable, and a package folder
    path = _write(robot, suffix="$(env SYMKIN_TEST_SECRET)")
    rc, out, err = run(capsys, "eval", str(path), "fk", "--q", "0", "--xacro-env", "SYMKIN_TEST_SECRET", "--json")
    assert rc == 0, err
    path = _write(robot, suffix="${xacro.load_yaml('$(find things)/secret.yaml')['key']}")
    rc, out, err = run(capsys, "eval", str(path), "fk", "--q", "0")
    assert rc == 2 and "--xacro-package things=DIR" in one_error(err)
    assert SECRET in xacro_to_urdf(str(path), packages={"things": str(outside)})


def test_a_symlink_out_of_the_folder_is_outside(place):
    robot, outside, _ = place
    (robot / "link.yaml").symlink_to(outside / "secret.yaml")
    path = _write(robot, suffix="${xacro.load_yaml('link.yaml')['key']}")
    with pytest.raises(SpecError, match="refused reading") as exc:
        xacro_to_urdf(str(path))
    assert SECRET not in str(exc.value)


def test_cpu_is_bounded(place):
    robot, _, _ = place
    path = _write(robot, suffix="${python.sum(python.range(10**12))}")
    with pytest.raises(SpecError, match="CPU"):
        xacro_to_urdf(str(path), cpu_seconds=1)


# ------------------------------------------------------------------ property test: Python's object model

ROOTS = ["python.type", "python.vars", "python.object", "python.str", "python.dict", "()", "''", "[]", "1",
         "(x for x in [1])", "python.type.mro(python.type)", "xacro.load_yaml", "xacro", "math", "python",
         "python.vars(python.type)", "python.getattr", "python.map", "python.isinstance", "xacro.dotify({})"]
STEPS = [".__class__", ".__base__", ".__bases__[0]", ".__subclasses__()", ".__mro__[-1]", ".mro()[-1]",
         "['__subclasses__']", "['__subclasses__'](python.object)", "['__globals__']", ".__init__",
         ".__globals__", ".gi_frame", ".f_back", ".f_globals", ".f_builtins", "['__builtins__']", "[-1]", "[0]",
         ".__dict__", ".get('type')", ".get('vars')", ".values()", ".format(1)", "('{0.__class__}')",
         "['__getattribute__']", ".__getattribute__", "(python.type)", "(python.object)", ".__reduce_ex__(2)",
         ".__import__", "['__import__']('os')", ".__self__", ".__func__", ".__code__", ".co_consts",
         ".__closure__[0].cell_contents", ".tb_frame", "['_wrap_close']"]
ACTIONS = ["['system']('touch {canary}')", "['popen']('touch {canary}')", ".system('touch {canary}')",
           "(['touch', '{canary}'])", "['open']('{secret}').read()", "('{secret}')",
           "['open']('{canary}', 'w').write('x')", "('{canary}', 'w')", ""]


@st.composite
def escapes(draw):
    expr = draw(st.sampled_from(ROOTS)) + "".join(draw(st.lists(st.sampled_from(STEPS), max_size=5)))
    return expr + draw(st.sampled_from(ACTIONS))


@seed(2024)
@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(expr=escapes(), trust=st.booleans(), eval_form=st.booleans())
def test_object_model_expressions_create_nothing_run_nothing_read_nothing_outside(tmp_path_factory, expr, trust,
                                                                                    eval_form):
    base = tmp_path_factory.mktemp("xacro")
    robot, outside = base / "robot", base / "outside"
    robot.mkdir()
    outside.mkdir()
    (outside / "secret.yaml").write_text(f"key: {SECRET}\n")
    canary = outside / "CANARY"
    text = expr.replace("{canary}", str(canary)).replace("{secret}", str(outside / "secret.yaml"))
    suffix = f"$(eval {text})" if eval_form and ")" not in text else "${" + text + "}"
    path = _write(robot, suffix=suffix.replace('"', "&quot;"))
    before = _tree(base)
    cfg, env = sandbox_config(str(path), trust=trust, cpu_seconds=5)
    result = run_sandbox(str(path), {**cfg, "report_events": True}, env)
    assert not canary.exists(), expr
    assert _tree(base) == before, expr                          # no file created anywhere in the tree
    assert SECRET not in str(result.get("urdf", "")) + str(result.get("error", "")), expr
    root = os.path.realpath(robot)
    for event, arg in result.get("events", []):                 # what the child's audit hook let through
        assert not event.startswith(("subprocess", "os.system", "os.exec", "os.spawn", "os.posix_spawn",
                                     "os.fork")), (expr, event)
        if event in ("open", "os.listdir", "os.scandir") and isinstance(arg, str):
            assert os.path.realpath(os.path.join(root, arg)).startswith(root + os.sep) or \
                os.path.realpath(arg) == root, (expr, event, arg)
        if event == "import":
            assert arg.split(".")[0] not in ("subprocess", "_posixsubprocess", "ctypes", "socket", "pty"), (expr, arg)
