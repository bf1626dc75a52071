"""symkin export: the C library, the Python module, the .casadi files, and the export rules.

One robot (ur5, 6 joints: big enough to exercise every function, quick to compile) is
exported and built once per module; planar2r (2 joints) serves the cheap rule tests.

Tolerances: the generated C evaluates the very expressions CasADi's virtual machine
evaluates, in the same order, so results agree to rounding (observed <= 1e-14); we allow
1e-10 absolute (M entries are O(1), tau O(100) N m, so 1e-10 is ~1e-12 relative).
"""
from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import textwrap
import warnings

import casadi as ca
import numpy as np
import pytest

import symkin
from helpers import PAYLOAD, PAYLOAD_CFLAGS, assert_batch_close, cached_make, export_payload, export_ur5, import_generated  # noqa: E402
from symkin import toolchain
from symkin.cli import main
from symkin.codegen import catalog
from symkin.codegen import export as ex
from symkin.codegen.render import is_own

SEED = 20261213
ATOL = 1e-10
WERROR = "-O2 -Wall -Wextra -Werror"
HAVE_CC = ex.find_compiler() is not None and shutil.which("make") is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler / make")


def _states(robot, k, seed=SEED):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1.5, 1.5, size=(k, robot.n)) for _ in range(3)]


def _reference(robot, key, *args):
    """The in-memory CasADi function of ``key`` on one state, as a NumPy array of the contract shape."""
    e = {x.key: x for x in catalog.collect(robot, catalog.DEFAULT_FUNCTIONS)}[key]
    value = np.array(e.function(*args[:e.n_in]), dtype=float)
    return value.reshape(e.out_shape) if len(e.out_shape) == 1 else value


def _import(path, name, backend=None):
    return import_generated(path, name, backend)


@pytest.fixture(scope="module")
def ur5():
    return symkin.load("ur5")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return export_ur5(tmp_path_factory, list(catalog.DEFAULT_FUNCTIONS) + ["ik"], cflags=WERROR)


# ----------------------------------------------------------------------------
# the C library


C_PROGRAM = """
#include <stdio.h>
#include <stdlib.h>
#include "ur5.h"
#define N 6
int main(int argc, char **argv) {{
  FILE *f = argc > 1 ? fopen(argv[1], "r") : NULL;
  int k, i, K;
  double *in[3], out[64], *batch;
  if (!f || fscanf(f, "%d", &K) != 1) return 2;
  for (i = 0; i < 3; ++i) in[i] = malloc(sizeof(double) * K * N);
  for (i = 0; i < 3; ++i) for (k = 0; k < K * N; ++k) if (fscanf(f, "%lf", &in[i][k]) != 1) return 3;
  fclose(f);
  batch = malloc(sizeof(double) * K * 64);
{calls}
  for (i = 0; i < 3; ++i) free(in[i]);
  free(batch);
  return 0;
}}
"""

C_CALL = """
  for (k = 0; k < K; ++k) {{
    if (ur5_{key}({args})) return 4;
    printf("{key} single");
    for (i = 0; i < {size}; ++i) printf(" %.17g", out[i]);
    printf("\\n");
  }}
  if (ur5_{key}_batch(K, {bargs}, batch, 1)) return 5;
  printf("{key} batch");
  for (i = 0; i < K * {size}; ++i) printf(" %.17g", batch[i]);
  printf("\\n");
"""


def test_c_program_linked_against_the_library_gives_the_casadi_numbers(ur5, built, tmp_path):
    out, _ = built
    exported = catalog.collect(ur5, catalog.DEFAULT_FUNCTIONS)
    calls = "".join(C_CALL.format(key=e.key, size=e.out_size,
                                  args=", ".join([f"in[{i}] + k * N" for i in range(e.n_in)] + ["out"]),
                                  bargs=", ".join(f"in[{i}]" for i in range(e.n_in))) for e in exported)
    (tmp_path / "check.c").write_text(C_PROGRAM.format(calls=calls))
    K = 3
    ins = _states(ur5, K)
    (tmp_path / "in.txt").write_text(f"{K}\n" + "\n".join(" ".join(repr(float(x)) for x in a.ravel()) for a in ins))
    cc = ex.find_compiler()
    subprocess.run([cc, "-O1", "-g", "-Wall", "-Wextra", "-Werror", f"-I{out}", "check.c", f"-L{out}", "-lur5",
                    f"-Wl,-rpath,{out}", "-o", "check"], cwd=tmp_path, check=True)
    text = subprocess.run(["./check", "in.txt"], cwd=tmp_path, check=True, capture_output=True, text=True).stdout
    lines = {}
    for line in text.splitlines():
        key, kind, *nums = line.split()
        lines.setdefault((key, kind), []).append(np.array([float(x) for x in nums]))
    for e in exported:
        batch = lines[(e.key, "batch")][0].reshape((K,) + e.out_shape)
        for k in range(K):
            want = _reference(ur5, e.key, *(a[k] for a in ins))
            single = lines[(e.key, "single")][k].reshape(e.out_shape)     # row-major, as documented
            np.testing.assert_allclose(single, want, atol=ATOL, rtol=0, err_msg=e.key)
            assert_batch_close(batch[k], single, err_msg=e.key)
    checked = []
    if shutil.which("valgrind"):
        run = subprocess.run(["valgrind", "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=all",
                              "-q", "./check", "in.txt"], cwd=tmp_path, capture_output=True, text=True)
        assert run.returncode == 0, run.stderr[-2000:]
        # valgrind emulates no AVX-512: on such a host the batch call runs another variant under it (the
        # scalar loop), which agrees to rounding (docs/codegen.md); the single-state lines are the same code
        grind = [line.split() for line in run.stdout.splitlines()]
        assert [g[:2] for g in grind] == [line.split()[:2] for line in text.splitlines()]
        for g, line in zip(grind, text.splitlines()):
            native = np.array([float(x) for x in line.split()[2:]])
            if g[1] == "single":
                assert g == line.split()
            else:
                assert_batch_close(np.array([float(x) for x in g[2:]]), native, err_msg=g[0])
        checked.append("valgrind")
    # and the library's source itself under AddressSanitizer + UBSan (no valgrind needed)
    build = subprocess.run([cc, "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                            f"-I{out}", "check.c", str(out / "ur5.c"), "-lm", "-o", "check_asan"],
                           cwd=tmp_path, capture_output=True, text=True)
    if build.returncode == 0:
        run = subprocess.run(["./check_asan", "in.txt"], cwd=tmp_path, capture_output=True, text=True,
                             env=dict(os.environ, ASAN_OPTIONS="detect_leaks=1"))
        assert run.returncode == 0 and run.stderr == "", run.stderr[-2000:]
        assert run.stdout == text
        checked.append("asan")
    if not checked:
        warnings.warn("neither valgrind nor -fsanitize=address is available: the memory check did not run")
        pytest.skip("no valgrind and no AddressSanitizer: the memory check did not run")


def test_the_header_documents_every_function_and_the_storage_order(ur5, built):
    out, _ = built
    h = (out / "ur5.h").read_text()
    assert "ROW-MAJOR" in h
    for e in catalog.collect(ur5, catalog.DEFAULT_FUNCTIONS):
        sig = f"int ur5_{e.key}({''.join(f'const double *{a}, ' for a in e.in_names)}double *{e.out_name});"
        assert sig in h
        ins = ''.join(f'const double *{a}, ' for a in e.in_names)
        assert f"long ur5_{e.key}_batch(long n_states, {ins}double *{e.out_name}, int threads);" in h
        assert f"long ur5_{e.key}_batch_f32(long n_states, {ins.replace('double', 'float')}float *{e.out_name}, " \
               "int threads);" in h


@needs_cc
def test_the_makefile_honours_cflags(built, tmp_path):
    out, _ = built
    for f in out.iterdir():
        if f.suffix in (".c", ".h", ".inc") or f.name == "Makefile":
            shutil.copy(f, tmp_path / f.name)
    run = subprocess.run(["make", "-n", "all", "CFLAGS=-O1 -DSYMKIN_MARK"], cwd=tmp_path, capture_output=True,
                         text=True, check=True)
    assert "-O1 -DSYMKIN_MARK" in run.stdout and "-O3" not in run.stdout
    # the batch kernels of this machine alone, as `symkin export` builds them (BATCH_FLAGS): the bench times
    # the single-state functions; every kernel variant of ur5 is compiled warning-free by the CMake test
    # (tests/test_codegen_ships.py), of planar2r by the compile-time variants (test_codegen_batch_builds.py)
    # (through the run's build cache, helpers.cached_make: the same sources, command and compiler as an
    # earlier build copy its ur5_bench). The library's objects are those of the export's own build (the
    # same CFLAGS and BATCH_FLAGS: `built` is exported with WERROR), taken out of libur5.a and made newer
    # than their sources, so `make bench` compiles (with -Werror) and links ur5_bench.c alone.
    cc = ex.find_compiler()
    objects = subprocess.run(["ar", "t", str(out / "libur5.a")], capture_output=True, text=True, check=True).stdout.split()
    make_objects = re.search(r"^OBJECTS = (.*)$", (tmp_path / "Makefile").read_text(), re.M).group(1).split()
    assert sorted(objects) == sorted(make_objects), (objects, make_objects)
    subprocess.run(["ar", "x", str(out / "libur5.a")], cwd=tmp_path, check=True)
    old = os.stat(tmp_path / "Makefile").st_mtime - 60
    for f in tmp_path.iterdir():
        if f.suffix in (".c", ".h", ".inc") or f.name == "Makefile":
            os.utime(f, (old, old))
    stamps = {o: (tmp_path / o).stat().st_mtime_ns for o in objects}
    cached_make(tmp_path, ["make", "-s", "bench", f"CC={cc}", f"CFLAGS={WERROR}",
                           f"BATCH_FLAGS={toolchain.batch_flags(cc, False)}"], cc)
    assert stamps == {o: (tmp_path / o).stat().st_mtime_ns for o in objects}      # the export's objects, reused
    timing = subprocess.run(["./ur5_bench", "1000"], cwd=tmp_path, capture_output=True, text=True, check=True).stdout
    assert [line.split()[0] for line in timing.splitlines()] == [e.key for e in catalog.collect(
        symkin.load("ur5"), catalog.DEFAULT_FUNCTIONS)]
    assert all(line.split()[2:] == ["ns/call"] and float(line.split()[1]) > 0 for line in timing.splitlines())


def test_the_library_needs_only_libm_and_libc(built):
    out, _ = built
    if not shutil.which("ldd"):
        pytest.skip("no ldd")
    text = subprocess.run(["ldd", str(out / "libur5.so")], capture_output=True, text=True).stdout
    libs = {line.split()[0] for line in text.splitlines() if "=>" in line}
    # libmvec: glibc's vector sin/cos (the joint angles', symkin.codegen.trig), part of libm (-lm links it)
    assert {lib.split(".so")[0] for lib in libs} <= {"libm", "libmvec", "libc"}, libs


# ----------------------------------------------------------------------------
# the Python module (in this process; the NumPy-only venv test is test_codegen_venv.py)


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_python_module_matches_casadi_single_and_batched(ur5, built, backend):
    out, _ = built
    m = _import(out, "ur5", backend)
    assert m.BACKEND == backend
    assert m.n == 6 and m.joint_names == ur5.joint_names
    np.testing.assert_array_equal(m.lower, ur5.lower)
    np.testing.assert_array_equal(m.upper, ur5.upper)
    K = 4
    ins = _states(ur5, K, seed=SEED + 1)
    calls = {"fk": 1, "M": 1, "g": 1, "C": 2, "tau": 3, "qdd": 3}
    for key, n_in in calls.items():
        f = getattr(m, key)
        batch = f(*ins[:n_in])
        for k in range(K):
            args = [a[k] for a in ins[:n_in]]
            want = _reference(ur5, key, *args)
            got = f(*args)
            assert got.shape == want.shape
            np.testing.assert_allclose(got, want, atol=ATOL, rtol=0, err_msg=key)
            assert_batch_close(batch[k], got, err_msg=key)
            np.testing.assert_array_equal(f(*[list(a) for a in args]), got)   # lists are converted
        assert batch.shape == (K,) + want.shape
    for frame in ("base", "space", "body"):
        q = ins[0][0]
        np.testing.assert_allclose(m.jacobian(q, frame=frame), _reference(ur5, f"jacobian_{frame}", q), atol=ATOL)
        assert m.jacobian(ins[0], frame).shape == (K, 6, 6)
    np.testing.assert_array_equal(m.jacobian(ins[0][0]), m.jacobian(ins[0][0], frame="base"))


def test_python_module_rejects_bad_input_clearly(built):
    out, _ = built
    for backend in ("extension", "ctypes"):
        m = _import(out, "ur5", backend)
        q = np.zeros(6)
        with pytest.raises(ValueError, match="shape"):
            m.fk(np.zeros(5))
        with pytest.raises(ValueError, match="same N"):
            m.C(np.zeros((3, 6)), np.zeros((2, 6)))
        with pytest.raises(ValueError, match="frame"):
            m.jacobian(q, frame="world")
        with pytest.raises(TypeError):
            m.tau(q, q)
    m = _import(out, "ur5", "extension")
    np.testing.assert_array_equal(m.C(q=np.ones(6), qd=np.ones(6)), m.C(np.ones(6), np.ones(6)))
    np.testing.assert_array_equal(m.fk(np.arange(6)), m.fk(np.arange(6.0)))            # ints converted
    np.testing.assert_array_equal(m.fk(np.ones((6, 2))[:, 0]), m.fk(np.ones(6)))       # strided input


def test_ik_fragment_is_included_when_asked(ur5, built):
    out, _ = built
    assert (out / "ur5_ik.c").is_file() and "ur5_ik(" in (out / "ur5.h").read_text()
    m = _import(out, "ur5")
    q = np.array([0.3, -1.0, 1.2, 0.4, 0.5, -0.2])
    result = m.ik(m.fk(q), q0=q + 0.05)
    q_found = result[0] if isinstance(result, tuple) else result
    np.testing.assert_allclose(m.fk(q_found), m.fk(q), atol=1e-6)


@needs_cc
def test_missing_library_or_another_spec_is_a_clear_error(tmp_path):
    robot = symkin.load("planar2r")
    # a: only its module is used (rendered as by a build: the build runs after the files are rendered)
    ex.export(robot, tmp_path / "a", targets=["python"], functions=["fk"], build=False)
    ex.export(robot.with_parameters({"a1": 2.0}), tmp_path / "b", targets=["python"], functions=["fk"])
    # a: module only, no library -> says what is missing and how to build it
    (tmp_path / "lonely").mkdir()
    shutil.copy(tmp_path / "a" / "planar2r.py", tmp_path / "lonely" / "planar2r.py")
    with pytest.raises(ImportError, match=r"libplanar2r.so is missing; build it with `make -C"):
        _import(tmp_path / "lonely", "planar2r")
    # a's module next to b's library and extension -> another spec
    shutil.copy(tmp_path / "a" / "planar2r.py", tmp_path / "b" / "planar2r.py")
    for backend in ("extension", "ctypes"):
        with pytest.raises(ImportError, match="built for another spec"):
            _import(tmp_path / "b", "planar2r", backend)


# ----------------------------------------------------------------------------
# the casadi target


def test_loaded_casadi_functions_equal_the_in_memory_ones(ur5, built):
    out, _ = built
    q, qd, qdd = (a[0] for a in _states(ur5, 1, seed=SEED + 2))
    for e in catalog.collect(ur5, catalog.DEFAULT_FUNCTIONS):
        f = ca.Function.load(str(out / f"ur5_{e.key}.casadi"))
        args = [q, qd, qdd][:e.n_in]
        assert f.name_in() == e.function.name_in() and f.name_out() == e.function.name_out()
        np.testing.assert_array_equal(np.array(f(*args)), np.array(e.function(*args)))
        if e.key in ("fk", "g", "M"):                      # derivatives survive the round trip
            J = f.jacobian()
            Jm = e.function.jacobian()
            np.testing.assert_allclose(np.array(J(q, 0)), np.array(Jm(q, 0)), atol=1e-12)


# ----------------------------------------------------------------------------
# export rules


def test_every_generated_file_has_the_header_and_exporting_twice_gives_identical_bytes():
    r1 = symkin.load("planar2r")
    a = ex.render_files(r1)
    b = ex.render_files(symkin.load("planar2r"))
    assert a == b
    for fname, text in a.items():
        if not fname.endswith(".casadi"):
            first = text.splitlines()[0]
            assert is_own(text), fname
            assert symkin.__version__ in first and "planar2r" in first and r1.spec_hash in first
            assert "Do not edit" in first


@needs_cc
def test_export_into_a_folder_twice_gives_identical_files(tmp_path):
    robot = symkin.load("planar2r")
    ex.export(robot, tmp_path / "x", build=False)
    first = {p.name: p.read_bytes() for p in (tmp_path / "x").iterdir()}
    res = ex.export(symkin.load("planar2r"), tmp_path / "x", build=False)
    assert res.kept == []
    assert {p.name: p.read_bytes() for p in (tmp_path / "x").iterdir()} == first
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".x.symkin-")]   # no temp folder left


def test_a_foreign_file_is_kept_and_reported(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "planar2r.h").write_text("/* mine */\n")
    (out / "planar2r_fk.casadi").write_text("also mine\n")
    (out / "notes.txt").write_text("unrelated\n")
    assert main(["export", "planar2r", "--out", str(out), "--no-build"]) == 0
    err = capsys.readouterr().err
    assert (out / "planar2r.h").read_text() == "/* mine */\n"
    assert (out / "planar2r_fk.casadi").read_text() == "also mine\n"
    assert (out / "notes.txt").read_text() == "unrelated\n"
    assert "warning:" in err and "planar2r.h" in err and "planar2r_fk.casadi" in err
    assert is_own((out / "planar2r.c").read_text())
    # a second export replaces its own files (and still keeps the foreign ones); a file of its own
    # that was edited since no longer has the recorded hash: it is foreign now, kept (--force replaces it)
    (out / "planar2r.c").write_text((out / "planar2r.c").read_text() + "/* edited */\n")
    (out / "planar2r.py").write_text("# not what symkin wrote\n")
    (out / "planar2r.py").unlink()
    assert main(["export", "planar2r", "--out", str(out), "--no-build"]) == 0
    err = capsys.readouterr().err
    assert "edited" in (out / "planar2r.c").read_text() and "planar2r.c" in err and "--force" in err
    assert is_own((out / "planar2r.py").read_text())                       # a missing own file comes back
    assert (out / "planar2r.h").read_text() == "/* mine */\n"
    assert main(["export", "planar2r", "--out", str(out), "--no-build", "--force"]) == 0
    assert "edited" not in (out / "planar2r.c").read_text()
    assert (out / "planar2r.h").read_text() != "/* mine */\n"              # --force replaces foreign files too


def test_a_failed_export_leaves_the_folder_untouched(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("x")

    def broken(*a, **k):
        raise RuntimeError("boom")
    monkeypatch.setattr(ex, "_build", broken)
    with pytest.raises(RuntimeError):
        ex.export(symkin.load("planar2r"), out, functions=["fk"])
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("name", ["my-arm", "9lives", "int", "class", "a b", ""])
def test_a_name_that_is_not_a_c_identifier_is_rejected(name, tmp_path, capsys):
    robot = symkin.load("planar2r")
    robot.name = name
    with pytest.raises(symkin.cli.UserError, match="as the name of generated code"):
        ex.render_files(robot)
    if name:
        assert main(["export", "planar2r", "--out", str(tmp_path / "o"), "--name", name]) == 2
        assert "error:" in capsys.readouterr().err and not (tmp_path / "o").exists()


WEIRD_URDF = """<robot name="weird">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1 */ int evil; /* &quot;\\&quot;) ??/ #" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2&#10;import os; os.system('touch PWNED') &#x95a2;" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="1 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.mark.skipif(not HAVE_CC, reason="needs a C compiler and make")
def test_joint_names_cannot_inject_code(tmp_path, monkeypatch):
    """URDF joint names may hold anything; in the generated C comment, C strings and Python they
    stay text: the export builds with -Werror, and both the module and the library return them."""
    import ctypes
    monkeypatch.chdir(tmp_path)
    (tmp_path / "weird.urdf").write_text(WEIRD_URDF, encoding="utf-8")
    robot = symkin.load(str(tmp_path / "weird.urdf"))
    names = ["j1 */ int evil; /* \"\\\") ??/ #", "j2\nimport os; os.system('touch PWNED') \u95a2"]
    assert robot.joint_names == names
    out = tmp_path / "out"
    ex.export(robot, out, functions=["fk"], cflags=WERROR)
    module = _import(out, "weird")
    assert module.joint_names == names and not (tmp_path / "PWNED").exists()
    lib = ctypes.CDLL(str(out / "libweird.so"))
    lib.weird_joint_name.restype = ctypes.c_char_p
    assert [lib.weird_joint_name(i).decode("utf-8") for i in range(2)] == names
    assert np.allclose(module.fk(np.zeros(2))[:3, 3], [1, 0, 0])


@pytest.mark.parametrize("argv, message", [
    (["export", "planar2r"], "--out"),
    (["export", "planar2r", "--out", "X", "--target", "rust"], "unknown target 'rust'"),
    (["export", "planar2r", "--out", "X", "--target", ""], "--target"),
    (["export", "planar2r", "--out", "X", "--functions", "fk,energy"], "unknown function 'energy'"),
    (["export", "no_such_robot", "--out", "X"], "unknown robot"),
    (["export", "planar2r", "--out", "X", "--param", "zz=1"], "--param: planar2r has no parameter 'zz'"),
    (["export", "planar2r", "--out", "X", "--param", "a1"], "NAME=VALUE"),
    (["export", "planar2r", "--out", "X", "--cflags", "-O2; touch PWNED"], "--cflags: '-O2;' is not a compiler flag"),
    (["export", "planar2r", "--out", "X", "--cflags", "-O2 $(touch PWNED)"], "is not a compiler flag"),
    (["export", "planar2r", "--out", "X", "--cflags", "-O2 `touch PWNED`"], "is not a compiler flag"),
    (["export", "planar2r", "--out", "X", "--cflags", "-O2 'unbalanced"], "--cflags: cannot split"),
])
def test_bad_arguments_give_one_error_line_and_exit_2(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and message in err[0], err
    assert not (tmp_path / "X").exists() and not (tmp_path / "PWNED").exists()


def test_an_unknown_registry_function_is_a_clear_error(monkeypatch):
    robot = symkin.load("planar2r")

    def missing(quantity, **opts):
        raise ValueError(f"unknown quantity {quantity!r}")
    monkeypatch.setattr(robot, "function", missing)
    with pytest.raises(symkin.cli.UserError, match="function 'M' is not available for planar2r"):
        catalog.collect(robot, ["M"])


def test_a_parameter_given_with_param_is_compiled_in(tmp_path, capsys):
    spec = tmp_path / "arm.yaml"
    spec.write_text(textwrap.dedent("""\
        name: onelink
        convention: dh
        parameters: {a1: null}
        joints:
          - {name: q1, type: revolute, a: a1, alpha: 0, d: 0, theta: 0}
        """))
    assert main(["export", str(spec), "--out", str(tmp_path / "o"), "--functions", "fk,ik", "--no-build"]) == 2
    err = capsys.readouterr().err
    assert "cannot export ik" in err and "a1" in err and "--param" in err
    assert main(["export", str(spec), "--out", str(tmp_path / "o"), "--functions", "fk", "--no-build",
                 "--param", "a1=0.5"]) == 0
    text = (tmp_path / "o" / "onelink.c").read_text()
    assert "0.5" in text or "5.0000000000000000e-01" in text
    assert "onelink_n_params" not in text and "const double *p" not in text


def test_out_must_be_a_writable_folder(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    assert main(["export", "planar2r", "--out", str(tmp_path / "afile"), "--no-build"]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert (tmp_path / "afile").read_text() == "x"


def test_no_friction_exports_the_rigid_body_dynamics(tmp_path, capsys):
    """`--no-friction`: the exported tau equals the --no-friction CasADi tau (puma560 has friction)."""
    import casadi
    import symkin
    from symkin.cli import main as cli_main
    robot = symkin.load("puma560")
    assert robot.has_friction and not robot.without_friction().has_friction
    out = tmp_path / "rigid"
    assert cli_main(["export", "puma560", "--out", str(out), "--target", "casadi", "--functions", "tau",
                     "--no-friction"]) == 0
    f = casadi.Function.load(str(out / "puma560_tau.casadi"))
    q, qd, qdd = [0.1] * 6, [0.5, -0.4, 0.3, 0.2, -0.1, 0.6], [0.0] * 6
    rigid = np.array(robot.function("tau", friction=False)(q, qd, qdd)).ravel()
    full = np.array(robot.function("tau", friction=True)(q, qd, qdd)).ravel()
    assert np.allclose(np.array(f(q, qd, qdd)).ravel(), rigid, atol=1e-12)
    assert not np.allclose(rigid, full)





def test_casadi_target_keeps_free_parameters_as_input_p(tmp_path, capsys):
    """A payload mass m and a length l left symbolic: the .casadi functions take them as `p`."""
    import casadi
    spec = tmp_path / "payload.yaml"
    spec.write_text(PAYLOAD)
    out = tmp_path / "out"
    assert main(["export", str(spec), "--out", str(out), "--target", "casadi", "--functions", "M,g"]) == 0
    g = casadi.Function.load(str(out / "payload_g.casadi"))
    assert g.name_in() == ["q", "p"]
    robot = symkin.load(str(spec))
    fixed = robot.with_parameters({"m": 3.0, "l": 0.7}).function("g")
    assert np.allclose(np.array(g([0.2, 0.4], [3.0, 0.7])), np.array(fixed([0.2, 0.4])), atol=1e-12)


@pytest.mark.skipif(not HAVE_CC, reason="needs a C compiler and make")
@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_c_and_python_targets_take_free_parameters_as_p(tmp_path_factory, backend):
    """The same p in C and in the NumPy-only module (a payload that changes without re-export):
    equal to the robot with the values filled in, single states and batches (p shared). One export
    (C and Python, WERROR) for both backends and test_codegen_batch_builds.py (helpers.export_payload)."""
    assert PAYLOAD_CFLAGS == WERROR
    out = export_payload(tmp_path_factory)
    robot = symkin.load(str(out.parent / "payload.yaml"))
    header = (out / "payload.h").read_text()
    assert "int payload_M(const double *q, const double *p, double *M);" in header
    assert "p[2] = { m, l }" in header and "PAYLOAD_N_PARAMS 2" in header
    m = _import(out, "payload", backend)
    assert m.BACKEND == backend and m.parameter_names == ["m", "l"]
    rng = np.random.default_rng(7)
    Q, V, A = rng.uniform(-2, 2, (3, 5, 2))
    for pv in ([3.0, 0.7], [0.5, 1.2]):
        fixed = robot.with_parameters(dict(zip(["m", "l"], pv)))
        for q, v, a in zip(Q, V, A):
            np.testing.assert_allclose(m.M(q, pv), np.array(fixed.function("M")(q)), atol=1e-12)
            np.testing.assert_allclose(m.tau(q, v, a, pv), np.array(fixed.function("tau")(q, v, a)).ravel(), atol=1e-12)
            np.testing.assert_allclose(m.jacobian(q, pv, frame="body"),
                                       np.array(fixed.function("jacobian", frame="body")(q)), atol=1e-12)
        batch = m.qdd(Q, V, A, pv)
        assert batch.shape == (5, 2)
        for k in range(5):
            np.testing.assert_allclose(batch[k], m.qdd(Q[k], V[k], A[k], pv), atol=1e-12)
    with pytest.raises(ValueError, match="p"):
        m.M(Q[0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="p"):
        m.M(Q, np.ones((5, 2)))                  # one p for the whole batch
    with pytest.raises(TypeError):
        m.M(Q[0])
    lib = ctypes.CDLL(str(out / "libpayload.so"))
    lib.payload_param_name.restype = ctypes.c_char_p
    assert lib.payload_n_params() == 2 and [lib.payload_param_name(i) for i in range(3)] == [b"m", b"l", None]


