"""The command line under adversarial options: one ``error:`` line and exit 2 for each, JSON that is
always valid, no silently ignored flag, long chains refused early with the limit named."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symkin.toolchain import checked_cflags, flag_problem
from symkin import limits
from helpers import run, one_error  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def chain_spec(n, name="chain"):
    rows = [f"  - {{name: j{k + 1}, type: revolute, a: 0.1, alpha: {1.5707963 if k % 2 else 0}, d: 0.05, theta: 0, "
            f"link: {{mass: 1, com: [-0.05, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}}}}" for k in range(n)]
    return f"name: {name}\nconvention: dh\njoints:\n" + "\n".join(rows) + "\n"


def chain_urdf(n):
    out = ['<robot name="u">', '<link name="l0"/>']
    for k in range(1, n + 1):
        out.append(f'<link name="l{k}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
                   f'ixy="0" ixz="0" iyz="0"/></inertial></link>')
        out.append(f'<joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
                   f'<origin xyz="0.1 0 0.05" rpy="{1.5707963 if k % 2 else 0} 0 0"/><axis xyz="0 0 1"/>'
                   f'<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>')
    return "\n".join(out + ["</robot>"])


# ----------------------------------------------------------------------------- numbers and options


@pytest.mark.parametrize("q", ["1_0,0", "0x1,0", "1j,0", "0b1,0", "1__0,0", "١,0"])
def test_python_only_number_syntax_is_refused(capsys, q):
    rc, out, err = run(capsys, "eval", "planar2r", "fk", "--q", q)
    assert rc == 2 and out == "" and "is not a number" in one_error(err)


def test_decimal_numbers_still_parse(capsys):
    rc, out, _ = run(capsys, "eval", "planar2r", "fk", "--q", "+1.5e-1, .2", "--json")
    assert rc == 0 and np.array(json.loads(out)["value"]).shape == (4, 4)
    rc, _, err = run(capsys, "eval", "planar2r", "fk", "--q", "0,0", "--param", "a1=1_0")
    assert rc == 2 and "is not a number" in one_error(err)


@pytest.mark.parametrize("argv, flags", [
    (["fk", "--frame", "body"], "--frame"),
    (["fk", "--qd", "1,1"], "--qd"),
    (["M", "--qd", "1,1", "--qdd", "1,1"], "--qd, --qdd"),
    (["jacobian", "--point", "0,0,0"], "--point"),
    (["g", "--no-friction"], "--no-friction"),
    (["C", "--qd", "1,1", "--wrench", "1,0,0,0,0,0"], "--wrench"),
    (["tau", "--qd", "0,0", "--qdd", "0,0", "--tau", "1,1"], "--tau"),
])
def test_eval_refuses_options_that_do_not_apply(capsys, argv, flags):
    rc, out, err = run(capsys, "eval", "planar2r", argv[0], "--q", "0,0", *argv[1:])
    assert rc == 2 and out == "" and f"{argv[0]} does not take {flags}" in one_error(err)


def test_eval_options_that_apply_are_accepted(capsys):
    for argv in (["jacobian", "--frame", "body"], ["fk", "--point", "1,0,0"], ["tau", "--qd", "0,0", "--qdd", "0,0",
                                                                           "--no-friction"],
                 ["statics", "--wrench", "1,0,0,0,0,0", "--frame", "space"], ["jacobian_dot", "--qd", "1,1"]):
        rc, _, err = run(capsys, "eval", "planar2r", argv[0], "--q", "0,0", *argv[1:])
        assert rc == 0, err


# ----------------------------------------------------------------------------- outputs


@pytest.mark.parametrize("argv", [["export", "planar2r", "--out", ""], ["derive", "planar2r", "--fk", "--out", ""],
                                  ["draw", "planar2r", "--q", "0,0", "--out", ""],
                                  ["export", "planar2r", "--out", "  "]])
def test_an_empty_output_path_is_an_error_not_the_current_directory(capsys, tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and "--out" in one_error(err) and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", [["eval", "planar2r", "fk", "--q", "0,0"], ["derive", "planar2r", "--fk"],
                                  ["robots", "--json"]])
def test_a_full_disk_on_stdout_is_one_error_line(argv):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "symkin", *argv], stdout=full, stderr=subprocess.PIPE,
                              text=True, env=env, timeout=300)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: cannot write the output") and proc.stderr.count("\n") == 1, proc.stderr


@pytest.mark.parametrize("budget", ["inf", "1e30", "nan", "0", "-1", "1000001"])
def test_derive_budget_must_be_finite_and_bounded(capsys, budget):
    rc, out, err = run(capsys, "derive", "planar2r", "--fk", "--budget", budget)
    assert rc == 2 and out == "" and "--budget" in one_error(err)


@pytest.mark.parametrize("title", ["$\\bad$", "\\bad", "$x^{$", "50%$"])
def test_draw_titles_are_plain_text(capsys, tmp_path, title):
    pytest.importorskip("matplotlib")
    rc, out, err = run(capsys, "draw", "planar2r", "--q", "0,0", "--out", str(tmp_path / "a.png"), "--title", title,
                       "--quiet")                                 # --quiet: no 'wrote' line; no warning either
    assert rc == 0 and err == "" and (tmp_path / "a.png").stat().st_size > 1000


@pytest.mark.parametrize("title", ["a\nb", "x" * 201, "\x1b[31mred"])
def test_draw_titles_are_one_printable_line(capsys, tmp_path, title):
    rc, _, err = run(capsys, "draw", "planar2r", "--q", "0,0", "--out", str(tmp_path / "a.png"), "--title", title)
    assert rc == 2 and "--title" in one_error(err)


# ----------------------------------------------------------------------------- --cflags


@pytest.mark.parametrize("flags", ["-O2", "-O3 -march=native -mtune=generic", "-Ofast -ffast-math -fno-math-errno",
                                   "-O2 -Wall -Wextra -Werror -DNDEBUG -DLEVEL=2 -UFOO", "-g -std=c11 -fPIC -mavx2",
                                   "-fvisibility=hidden -pipe -Wno-unused-function"])
def test_accepted_cflags(flags):
    assert checked_cflags(flags) == flags.split()


@pytest.mark.parametrize("flag", ["-B/tmp/evil", "-B", "-wrapper", "-specs=/tmp/x.specs", "@/tmp/args",
                                  "-fplugin=/tmp/x.so", "-fplugin-arg-x=y", "-fprofile-generate=/tmp",
                                  "-fdump-tree-all", "-fuse-ld=/tmp/ld", "-Wl,-rpath,/tmp", "-Wa,--defsym", "-Wp,-x",
                                  "-I/tmp", "-L/tmp", "-o", "/tmp/out", "-x", "--param=x", "-march=/tmp", "-DX=$(id)",
                                  "-O2;", "-save-temps", "-v", "-###", "-iquote/tmp", "-include/etc/passwd"])
def test_refused_cflags(capsys, tmp_path, flag):
    assert flag_problem(flag) is not None
    rc, _, err = run(capsys, "export", "planar2r", "--out", str(tmp_path / "o"), "--cflags", f"-O2 {flag}")
    assert rc == 2 and "--cflags" in one_error(err) and not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------- JSON and check ids


def test_check_json_has_stable_ids(capsys):
    from symkin.checks import CHECK_IDS
    rc, out, _ = run(capsys, "check", "planar2r", "--json", "--samples", "3")
    obj = json.loads(out)
    assert rc == 0 and [c["id"] for c in obj["checks"]] == list(CHECK_IDS)
    rc, out, _ = run(capsys, "check", "planar2r", "--json", "--samples", "3", "--seed", "5")
    assert [c["id"] for c in json.loads(out)["checks"]] == list(CHECK_IDS)


def test_check_json_never_holds_nan(capsys, tmp_path):
    """A model whose M overflows: the checks fail (null values), the JSON stays valid."""
    spec = tmp_path / "a.yaml"
    spec.write_text(chain_spec(2).replace("link: {mass: 1,", "motor: {inertia: 1, gear_ratio: 1e200}, link: {mass: 1,"))
    rc, out, _ = run(capsys, "check", str(spec), "--json", "--samples", "2")
    assert rc == 1 and "NaN" not in out and "Infinity" not in out
    assert any(c["value"] is None and not c["passed"] for c in json.loads(out)["checks"])


# ----------------------------------------------------------------------------- long chains


def test_derive_of_a_long_chain_is_refused_early_naming_the_limit(capsys, tmp_path):
    spec = tmp_path / "c.yaml"
    spec.write_text(chain_spec(60))
    rc, out, err = run(capsys, "derive", str(spec), "--fk")
    assert rc == 2 and out == "" and f"at most {limits.MAX_DERIVE_JOINTS}" in one_error(err)
    spec.write_text(chain_spec(limits.MAX_DERIVE_JOINTS + 1))
    rc, _, err = run(capsys, "derive", str(spec), "--fk")
    assert rc == 2 and "13 joints" in one_error(err)


@pytest.mark.parametrize("command", [["derive", "--fk"], ["check"], ["eval", "fk", "--q", "0"]])
def test_a_300_joint_urdf_is_refused_at_load_naming_the_limit(capsys, tmp_path, command):
    path = tmp_path / "u.urdf"
    path.write_text(chain_urdf(300))
    argv = [command[0], str(path), *command[1:]]
    rc, _, err = run(capsys, *argv)
    assert rc == 2 and f"300 moving joints; symkin models at most {limits.MAX_JOINTS}" in one_error(err)


def test_check_on_a_5000_link_chain_is_refused_early(capsys, tmp_path):
    path = tmp_path / "u.urdf"
    path.write_text(chain_urdf(5000))
    rc, _, err = run(capsys, "check", str(path))
    assert rc == 2 and f"at most {limits.MAX_LINKS}" in one_error(err)


def test_check_beyond_its_limit_is_refused_and_a_13_joint_chain_checks(capsys, tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(chain_spec(limits.MAX_CHECK_JOINTS + 1))
    rc, _, err = run(capsys, "check", str(path))
    assert rc == 2 and f"at most {limits.MAX_CHECK_JOINTS}" in one_error(err)
    path.write_text(chain_spec(13))
    rc, out, err = run(capsys, "check", str(path), "--json", "--samples", "2")
    obj = json.loads(out)
    assert rc == 0 and obj["passed"], err
    el = next(c for c in obj["checks"] if c["id"] == "lagrange_newton_euler")
    assert el["skipped"] and "12 joints" in el["detail"]


def test_a_spec_too_large_is_refused_before_it_is_parsed(capsys, tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(chain_spec(1000))
    rc, _, err = run(capsys, "eval", str(path), "fk", "--q", "0")
    assert rc == 2 and f"at most {limits.MAX_SPEC_BYTES}" in one_error(err)
