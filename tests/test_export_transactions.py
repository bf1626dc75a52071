"""symkin export as a transaction (issues 15 and 16): ownership by the manifest, re-exports that
cannot go stale, a failed build that changes nothing, a SIGKILL that leaves only temporaries,
two exports to one folder at once, and names that cannot break the generated files.

Builds are of planar2r's fk and M (or a 2-joint spec), under a second each. Slow builds are a
compiler wrapper that waits for a file the test creates (``CC``); killed processes are killed by the process group we started.
A folder is compared before and after by a snapshot (name, bytes, mode, inode, mtime of each entry).
"""
from __future__ import annotations

import ast
import ctypes
import copy
import dataclasses
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import symkin
from symkin.cli import main
from symkin.codegen import export as ex
from symkin.output import MANIFEST, Manifest

ROOT = Path(__file__).resolve().parents[1]
HAVE_CC = ex.find_compiler() is not None and shutil.which("make") is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler / make")
WERROR = "-O1 -Wall -Wextra -Werror"


def cli(argv) -> int:
    return main([str(a) for a in argv])


def snapshot(folder: Path) -> dict:
    out = {}
    for p in sorted(folder.iterdir()):
        st = os.lstat(p)
        out[p.name] = (st.st_mode, st.st_ino, st.st_mtime_ns, p.read_bytes() if p.is_file() else None)
    return out


def temporaries(folder: Path) -> list:
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}.symkin-"))


def run_python(code: str, *args, env=None) -> subprocess.CompletedProcess:
    """``python -B -c CODE ARGS``: importing an export to probe it writes no ``__pycache__`` into it (the
    tests compare the folder's contents before and after)."""
    env = dict(os.environ if env is None else env, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-B", "-c", code, *map(str, args)], capture_output=True, text=True,
                          env=env)


def symkin_cmd(*args) -> list:
    return [sys.executable, "-m", "symkin", *map(str, args)]


def slow_cc(tmp_path: Path, gate: Path) -> Path:
    """A C compiler that, before it links libNAME.so, waits until the file ``gate`` exists: an export
    holds its lock until the test lets it go (synchronised, not timed)."""
    cc = ex.find_compiler()
    script = tmp_path / "slow-cc"
    script.write_text(f'#!/bin/sh\ncase "$*" in *"-o lib"*) while [ ! -e "{gate}" ]; do sleep 0.02; done;; esac\n'
                      f'exec {shutil.which(cc)} "$@"\n')
    script.chmod(0o755)
    return script


def wait_for(predicate, timeout=60.0, what="condition"):
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def manifest_is_coherent(folder: Path, kind: str):
    """Every file the manifest gives to ``kind`` is there with the recorded hash."""
    m = json.loads((folder / MANIFEST).read_text())
    for name, e in m["files"].items():
        if e["kind"] == kind:
            assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == e["sha256"], name
    return m


# ---------------------------------------------------------------------------- ownership

LIST_LINE_URDF = """<robot name="listy">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="- `*`" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2&#10;- `*`" type="revolute"><parent link="b"/><child link="c"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_a_joint_named_like_a_markdown_list_line_cannot_make_a_second_export_overwrite_a_foreign_makefile(
        tmp_path, capsys):
    (tmp_path / "listy.urdf").write_text(LIST_LINE_URDF)
    out = tmp_path / "out"
    out.mkdir()
    (out / "Makefile").write_text("all:\n\t@echo the controller's own build\n")
    for _ in range(2):
        assert cli(["export", str(tmp_path / "listy.urdf"), "--out", str(out), "--no-build"]) == 0
        assert (out / "Makefile").read_text() == "all:\n\t@echo the controller's own build\n"
        err = capsys.readouterr().err
        assert "Makefile" in err and "kept it" in err and "--force" in err
    assert not re.search(r"^- `\*`", (out / "README.md").read_text(), flags=re.M)
    assert "Makefile" not in Manifest.read(out).files
    manifest_is_coherent(out, "export listy")


def test_a_file_with_the_symkin_header_is_not_symkins(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    fake = "/* Generated by symkin 0.1.0 from templates/c_header.h.j2: robot planar2r. Do not edit */\nmine\n"
    (out / "planar2r.h").write_text(fake)
    assert cli(["export", "planar2r", "--out", str(out), "--no-build", "--functions", "fk"]) == 0
    assert (out / "planar2r.h").read_text() == fake and "planar2r.h" in capsys.readouterr().err


# ---------------------------------------------------------------------------- re-exports cannot go stale


def _spec(tmp_path: Path, m2: float) -> Path:
    text = (ROOT / "symkin" / "robots" / "planar2r.yaml").read_text()
    spec = tmp_path / "planar2r.yaml"
    spec.write_text(re.sub(r"(?m)^  m2: .*$", f"  m2: {m2}", text))
    return spec


def _lib_M(folder: Path, q) -> np.ndarray:
    lib = ctypes.CDLL(str(folder / "libplanar2r.so"))
    out = np.zeros(4)
    qa = np.ascontiguousarray(q, dtype=float)
    assert lib.planar2r_M(qa.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p)) == 0
    return out.reshape(2, 2)


@needs_cc
def test_a_reexport_with_fewer_targets_leaves_nothing_stale(tmp_path):
    """Raise a link's mass and re-export the C only: the old module, extension and .casadi files
    go, `import planar2r` cannot give the old M, the library has the new one; foreign files stay."""
    out = tmp_path / "out"
    assert cli(["export", str(_spec(tmp_path, 0.8)), "--out", out, "--functions", "fk,M"]) == 0
    ext = [p.name for p in out.glob("_planar2r_ext*.so")]
    assert ext and (out / "planar2r.py").is_file() and (out / "planar2r_M.casadi").is_file()
    (out / "controller.c").write_text("int main(void) { return 0; }\n")
    heavy = _spec(tmp_path, 2.5)
    assert cli(["export", str(heavy), "--out", out, "--functions", "fk,M", "--target", "c"]) == 0
    left = sorted(p.name for p in out.iterdir())
    assert left == sorted([MANIFEST, "CMakeLists.txt", "Makefile", "README.md", "controller.c", "libplanar2r.a",
                           "libplanar2r.so", "planar2r.c", "planar2r.h", "planar2r_batch.c", "planar2r_bench.c",
                           "planar2r_kernels.inc"])
    q = [0.3, -0.7]
    want = np.array(symkin.load(str(heavy)).function("M")(q))
    np.testing.assert_allclose(_lib_M(out, q), want, atol=1e-12)
    run = run_python("import sys; sys.path.insert(0, sys.argv[1]); import planar2r", out)
    assert run.returncode != 0 and "No module named 'planar2r'" in run.stderr
    # fewer functions: the .casadi file of the one left out goes too
    assert cli(["export", str(heavy), "--out", out, "--functions", "fk,M", "--target", "casadi"]) == 0
    assert cli(["export", str(heavy), "--out", out, "--functions", "fk", "--target", "casadi"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "README.md", "controller.c",
                                                            "planar2r_fk.casadi"])
    manifest_is_coherent(out, "export planar2r")


def _source_hash_on_disk(folder: Path, name: str) -> str:
    """docs/codegen.md's rule: sha256 over the library's .c/.h/.inc files (not _NAME_ext.c, NAME_bench.c) in
    name order, each as name NUL text NUL, with the value NAME_source_hash() returns as 64 zeros."""
    h = hashlib.sha256()
    for p in sorted(folder.iterdir()):
        if p.suffix in (".c", ".h", ".inc") and p.name not in (f"_{name}_ext.c", f"{name}_bench.c"):
            text = re.sub(r'(source_hash\(void\) \{ return ")[0-9a-f]{64}"', r'\g<1>' + "0" * 64 + '"',
                          p.read_text(encoding="utf-8"))
            h.update(p.name.encode() + b"\0" + text.encode("utf-8") + b"\0")
    return h.hexdigest()


@needs_cc
def test_the_module_refuses_a_library_built_from_other_sources_of_the_same_spec(tmp_path):
    robot = symkin.load("planar2r")
    # a: only its module is used (rendered as by a build: the build runs after the files are rendered)
    ex.export(robot, tmp_path / "a", targets=["python"], functions=["fk"], build=False)
    ex.export(robot, tmp_path / "b", targets=["python"], functions=["fk", "M"])
    check = ("import sys; sys.path.insert(0, sys.argv[1]); import ctypes, planar2r as m; "
             "lib = ctypes.CDLL(sys.argv[1] + '/libplanar2r.so'); lib.planar2r_source_hash.restype = ctypes.c_char_p; "
             "print(m.BACKEND, m.SOURCE_HASH, lib.planar2r_source_hash().decode())")
    on_disk = _source_hash_on_disk(tmp_path / "b", "planar2r")
    envs = {b: dict(os.environ, SYMKIN_BACKEND="ctypes" if b == "ctypes" else "") for b in ("extension", "ctypes")}
    for backend, env in envs.items():
        run = run_python(check, tmp_path / "b", env=env)
        assert run.returncode == 0, run.stderr
        assert run.stdout.split() == [backend, on_disk, on_disk]
    # a's module (same spec, other functions) next to b's library and extension: refused, not used
    shutil.copy(tmp_path / "a" / "planar2r.py", tmp_path / "b" / "planar2r.py")
    for backend, env in envs.items():
        run = run_python("import sys; sys.path.insert(0, sys.argv[1]); import planar2r", tmp_path / "b", env=env)
        assert run.returncode != 0 and "built from other sources" in run.stderr, (backend, run.stderr)


# ---------------------------------------------------------------------------- all or nothing


@needs_cc
def test_an_export_whose_build_fails_leaves_the_folder_exactly_as_it_was(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    assert cli(["export", "planar2r", "--out", out, "--functions", "fk"]) == 0
    (out / "notes.txt").write_text("mine\n")
    before = snapshot(out)
    failing = tmp_path / "failing-cc"
    failing.write_text('#!/bin/sh\necho "cc: fatal error: disk quota exceeded" >&2\nexit 1\n')
    failing.chmod(0o755)
    monkeypatch.setenv("CC", str(failing))
    capsys.readouterr()
    assert cli(["export", "planar2r", "--out", out, "--functions", "fk,M,g", "--target", "c,python"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: building libplanar2r.so failed") and err.count("\n") == 1
    assert snapshot(out) == before and temporaries(out) == []
    run = run_python("import sys; sys.path.insert(0, sys.argv[1]); import planar2r; print(planar2r.fk([0, 0])[0, 3])", out)
    assert run.returncode == 0 and float(run.stdout) == pytest.approx(1.8)
    # into a folder that did not exist: it does not exist afterwards either
    assert cli(["export", "planar2r", "--out", tmp_path / "new" / "out", "--functions", "fk"]) == 2
    assert not (tmp_path / "new").exists()


def _killed_export(tmp_path: Path, out: Path) -> list:
    """Start an export whose compiler hangs, SIGKILL it (its whole process group) midway."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), CC=str(slow_cc(tmp_path, tmp_path / "never")))
    proc = subprocess.Popen(symkin_cmd("export", "planar2r", "--out", out, "--functions", "fk,M"), env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        wait_for(lambda: any(len(list((out.parent / t).iterdir())) >= 10 for t in temporaries(out)),
                 what="the export's temporary folder")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    return temporaries(out)


@needs_cc
def test_a_sigkill_midway_leaves_only_temporaries_that_the_next_export_or_clean_removes(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli(["export", "planar2r", "--out", out, "--functions", "fk", "--no-build"]) == 0
    before = snapshot(out)
    left = _killed_export(tmp_path, out)
    assert len(left) == 1 and snapshot(out) == before
    # it shadows nothing: the folder still imports as the earlier export
    assert run_python("import sys; sys.path.insert(0, sys.argv[1]); import planar2r", out).stderr.count(
        "libplanar2r.so is missing") == 1
    capsys.readouterr()
    assert cli(["export", "planar2r", "--out", out, "--clean"]) == 0
    assert temporaries(out) == [] and snapshot(out) == before and left[0] in capsys.readouterr().out
    left = _killed_export(tmp_path, out)
    assert len(left) == 1
    res = ex.export(symkin.load("planar2r"), out, functions=["fk"], build=False)
    assert res.cleaned == left and temporaries(out) == [] and res.kept == []


# ---------------------------------------------------------------------------- two exports at once

FRICTION_SPEC = """name: rubbing
convention: dh
gravity: [0, -9.81, 0]
joints:
  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0, friction: {viscous: 0.5, coulomb: 0.2},
     link: {mass: 1, com: [-0.5, 0, 0], inertia: [0, 0, 0.1, 0, 0, 0]}}
  - {name: q2, type: revolute, a: 0.8, alpha: 0, d: 0, theta: 0, friction: {viscous: 0.3, coulomb: 0.1},
     link: {mass: 0.8, com: [-0.4, 0, 0], inertia: [0, 0, 0.05, 0, 0, 0]}}
"""


@needs_cc
def test_two_exports_to_one_folder_take_turns(tmp_path):
    """`export rubbing` and `export rubbing --no-friction` at once: the second waits (and says so),
    `--no-wait` fails at once, and the folder ends as the last export, coherent in both backends."""
    spec = tmp_path / "rubbing.yaml"
    spec.write_text(FRICTION_SPEC)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    gate = tmp_path / "go"                      # both compilers link only once this file exists
    for which in ("first", "second"):
        (tmp_path / which).mkdir()
    common = ["export", spec, "--out", out, "--functions", "tau", "--target", "c,python"]
    procs = []

    def start(*extra, which):
        p = subprocess.Popen(symkin_cmd(*common, *extra), env=dict(env, CC=str(slow_cc(tmp_path / which, gate))),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs.append(p)
        return p
    try:
        first = start(which="first")
        wait_for(lambda: temporaries(out), what="the first export to take the lock")
        second = start("--no-friction", which="second")
        assert "waiting for another symkin process" in second.stderr.readline()
        fast = subprocess.run(symkin_cmd(*common, "--no-wait"), env=env, capture_output=True, text=True, timeout=120)
        assert fast.returncode == 2
        assert fast.stderr.count("\n") == 1 and "another symkin process is writing" in fast.stderr, fast.stderr
        gate.touch()                            # the first export links, commits and lets the second in
        for p in (first, second):
            _, err = p.communicate(timeout=120)
            assert p.returncode == 0, err
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    manifest_is_coherent(out, "export rubbing")
    assert temporaries(out) == []
    robot = symkin.load(str(spec))
    q, qd, qdd = [0.2, -0.4], [1.0, -0.5], [0.3, 0.1]
    rigid = np.array(robot.without_friction().function("tau")(q, qd, qdd)).ravel()
    full = np.array(robot.function("tau")(q, qd, qdd)).ravel()
    assert not np.allclose(rigid, full)
    for backend in ("extension", "ctypes"):
        run = run_python("import sys; sys.path.insert(0, sys.argv[1]); import rubbing; "
                         "print(rubbing.BACKEND, *rubbing.tau([0.2, -0.4], [1.0, -0.5], [0.3, 0.1]))", out,
                         env=dict(os.environ, SYMKIN_BACKEND="ctypes" if backend == "ctypes" else ""))
        assert run.returncode == 0, run.stderr
        name, *values = run.stdout.split()
        assert name == backend
        np.testing.assert_allclose([float(v) for v in values], rigid, atol=1e-12)


# ---------------------------------------------------------------------------- names in the generated files

SEPARATORS_URDF = """<robot name="seps">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="ls&#x2028;*/ int evil; /*&#x2029;ps&#x85;nel" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="astral &#x1F600; &#x202E;bidi" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="1 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


@needs_cc
def test_joint_names_with_line_separators_round_trip_exactly_in_both_backends(tmp_path):
    """U+2028/2029, NEL (from the URDF), vertical tab and form feed (given in Python: XML cannot hold
    them), an astral character: the header comment stays one comment (-Werror build, one line per
    name there), and `NAME.joint_names` and `NAME_joint_name(i)` give the names back unaltered."""
    (tmp_path / "seps.urdf").write_text(SEPARATORS_URDF, encoding="utf-8")
    robot = symkin.load(str(tmp_path / "seps.urdf"))
    names = ["ls\u2028*/ int evil; /*\u2029ps\x85nel \x0bvt\x0cff", "astral \U0001F600 \u202ebidi"]
    assert robot.joint_names[1] == names[1]
    robot = copy.copy(robot)          # a fresh memo: the symbols are made from the new names
    robot.joints = [dataclasses.replace(j, name=n) for j, n in zip(robot.joints, names)]
    out = tmp_path / "out"
    ex.export(robot, out, functions=["fk"], cflags=WERROR)
    header = (out / "seps.h").read_text(encoding="utf-8")
    start = header.index("/*\n")
    comment = header[start:header.index("*/\n", start)]
    for ch in "\u2028\u2029\x85\x0b\x0c\u202e":
        assert ch not in header, repr(ch)
    assert "int evil" in comment and len([ln for ln in comment.splitlines() if "evil" in ln]) == 1
    lib = ctypes.CDLL(str(out / "libseps.so"))
    lib.seps_joint_name.restype = ctypes.c_char_p
    assert [lib.seps_joint_name(i).decode("utf-8") for i in range(2)] == names
    for backend in ("extension", "ctypes"):
        run = run_python("import sys; sys.path.insert(0, sys.argv[1]); import seps; print(seps.BACKEND, ascii(seps.joint_names))",
                         out, env=dict(os.environ, SYMKIN_BACKEND="ctypes" if backend == "ctypes" else ""))
        assert run.returncode == 0, run.stderr
        got_backend, text = run.stdout.split(" ", 1)
        assert got_backend == backend and ast.literal_eval(text) == names
