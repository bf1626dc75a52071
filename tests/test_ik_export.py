"""The exported IK (symkin.codegen.ik.render_ik_c): C that compiles with -Wall -Wextra -Werror and
solves IK from a plain C program, and the Python wrapper (ctypes, and its NumPy fallback).
Solutions are checked with symkin's FK (itself checked against Pinocchio) to 2e-5 (the 1e-5
success tolerance on position and rotation, entrywise on the 4x4)."""
from __future__ import annotations

import importlib.util
import subprocess

import numpy as np
import pytest

import symkin
from symkin.codegen.ik import render_ik_c
from symkin.toolchain import find_compiler as compiler
from helpers import WHEEL3  # noqa: E402
from run_once import once

CFLAGS = ["-O3", "-Wall", "-Wextra", "-Werror"]


@pytest.fixture(scope="module")
def ur5():
    return symkin.load("ur5")


@pytest.fixture(scope="module")
def texts(ur5):
    return render_ik_c(ur5, "ur5_")


@pytest.fixture(scope="module")
def cc():
    c = compiler()
    if c is None:
        pytest.skip("no C compiler")
    return c


@pytest.fixture(scope="module")
def ik_object(texts, cc, tmp_path_factory):
    """ur5_ik.c compiled once per run (``run_once.once``) with CFLAGS (-Werror: no warning) and -fPIC:
    ``(folder, object)``; the plain C program and the shared library below are linked from it."""
    def build(folder):
        (folder / "ur5_ik.c").write_text(texts["c"])
        (folder / "ur5_ik.h").write_text(texts["h"])
        proc = subprocess.run([cc, *CFLAGS, "-fPIC", "-c", "-o", str(folder / "ur5_ik.o"), str(folder / "ur5_ik.c")],
                              capture_output=True, text=True)
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    folder = once(tmp_path_factory, "ik-export-ur5-ik-object", build)
    return folder, folder / "ur5_ik.o"


def targets(robot, count, seed):
    rng = np.random.default_rng(seed)
    fk = robot.function("fk")
    return [np.array(fk(q)) for q in rng.uniform(robot.lower, robot.upper, (count, robot.n))]


def test_deterministic(ur5, texts):
    assert render_ik_c(ur5, "ur5_") == texts
    assert "do not modify" in texts["c"].lower() and "row-major" in texts["h"].lower()


def test_c_program_solves_ik_without_python(ur5, ik_object, cc, tmp_path):
    include, obj = ik_object
    Ts = targets(ur5, 20, seed=5)
    rows = ",\n".join("{" + ", ".join(repr(float(v)) for v in T.ravel()) + "}" for T in Ts)   # row-major
    (tmp_path / "main.c").write_text(f"""#include <math.h>
#include <stdio.h>
#include "ur5_ik.h"
static const double targets[{len(Ts)}][16] = {{ {rows} }};
int main(void) {{
  int k, i;
  for (k = 0; k < {len(Ts)}; ++k) {{
    double q[6], err[2];
    int it, att;
    int status = ur5_ik(targets[k], NULL, NULL, NULL, 1e-5, 100, 1000, 0.0, 7ULL, q, err, &it, &att);
    printf("%d", status);
    for (i = 0; i < 6; ++i) printf(" %.17g", q[i]);
    printf(" %.3g %.3g\\n", err[0], err[1]);
  }}
  {{
    double bad[16] = {{0}}, q[6], err[2];
    bad[3] = NAN;
    printf("%d\\n", ur5_ik(bad, NULL, NULL, NULL, 1e-5, 100, 10, 0.0, 1ULL, q, err, NULL, NULL));
  }}
  return 0;
}}
""")
    exe = tmp_path / "ik_demo"
    proc = subprocess.run([cc, *CFLAGS, f"-I{include}", "-o", str(exe), str(tmp_path / "main.c"), str(obj), "-lm"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    fk = ur5.function("fk")
    lo, hi = np.array(ur5.lower), np.array(ur5.upper)
    for line, T in zip(out, Ts):
        vals = line.split()
        assert vals[0] == "0"
        q = np.array([float(v) for v in vals[1:7]])
        assert np.all(q >= lo) and np.all(q <= hi)
        assert np.allclose(np.array(fk(q)), T, atol=2e-5)
    assert out[-1] == "-1"                     # a NaN target is rejected


def load_module(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_python_wrapper_ctypes_and_numpy_fallback(ur5, texts, ik_object, cc, tmp_path, monkeypatch):
    proc = subprocess.run([cc, *CFLAGS, "-shared", "-fPIC", "-o", str(tmp_path / "libur5.so"), str(ik_object[1]), "-lm"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    # the wrapper is appended to the generated NumPy-only module; stand in for that module here
    (tmp_path / "ur5_ikmod.py").write_text('"""stand-in for the generated module"""\n' + texts["py"])
    mod = load_module(tmp_path / "ur5_ikmod.py", "ur5_ikmod")
    assert mod._ik_load() is not None
    fk = ur5.function("fk")
    for T in targets(ur5, 10, seed=6):
        q, ok, err = mod.ik(T, max_attempts=100, time_budget=0)    # restarts bounded by count, not the clock
        assert ok and err[0] < 1e-5 and err[1] < 1e-5
        assert np.allclose(np.array(fk(q)), T, atol=2e-5)
    with pytest.raises(ValueError, match="finite"):
        mod.ik(np.full((4, 4), np.nan))
    # no shared library: the same iteration in NumPy over the module's fk / jacobian
    jb = ur5.function("jacobian", frame="body")
    monkeypatch.setattr(mod, "_ik_c", [None])
    monkeypatch.setattr(mod, "fk", lambda q: np.array(fk(q)), raising=False)
    monkeypatch.setattr(mod, "jacobian", lambda q, frame="base": np.array(jb(q)), raising=False)
    for T in targets(ur5, 3, seed=7):
        q, ok, err = mod.ik(T, max_attempts=100, time_budget=0)    # restarts bounded by count, not the clock
        assert ok and np.allclose(np.array(fk(q)), T, atol=2e-5)


def test_symkin_export_with_ik(ur5, cc, tmp_path, monkeypatch):
    """`symkin export ur5 --functions fk,jacobian,ik`: the generated module's ik() runs the C."""
    from symkin import cli
    if subprocess.run(["make", "--version"], capture_output=True).returncode != 0:
        pytest.skip("no make")
    out = tmp_path / "out"
    assert cli.main(["export", "ur5", "--out", str(out), "--functions", "fk,jacobian,ik"]) == 0
    assert (out / "ur5_ik.c").is_file() and "ur5_ik(" in (out / "ur5.h").read_text()
    monkeypatch.syspath_prepend(str(out))
    mod = load_module(out / "ur5.py", "ur5_exported_ik")
    assert mod._ik_load() is not None                   # through the module's own _clib()
    fk = ur5.function("fk")
    for T in targets(ur5, 10, seed=8):
        q, ok, err = mod.ik(T, max_attempts=100, time_budget=0)    # restarts bounded by count, not the clock
        assert ok and np.all(q >= mod.lower) and np.all(q <= mod.upper)
        assert np.allclose(np.array(fk(q)), T, atol=2e-5) and np.allclose(mod.fk(q), T, atol=2e-5)


def test_exported_ik_with_continuous_joints(cc, tmp_path, monkeypatch):
    """Unbounded (continuous) joints: the C limits are +-INFINITY and the Python module still imports."""
    from symkin import cli
    if subprocess.run(["make", "--version"], capture_output=True).returncode != 0:
        pytest.skip("no make")
    spec = tmp_path / "wheel3.yaml"
    spec.write_text(WHEEL3)
    out = tmp_path / "out"
    assert cli.main(["export", str(spec), "--out", str(out), "--functions", "fk,jacobian,ik"]) == 0
    monkeypatch.syspath_prepend(str(out))
    mod = load_module(out / "wheel3.py", "wheel3_exported_ik")
    assert np.isinf(mod.lower[0]) and np.isinf(mod.upper[2])
    q_true = np.array([2.5, 0.4, -1.0])
    T = mod.fk(q_true)
    q, ok, err = mod.ik(T, q0=q_true + 0.1)
    assert ok and np.allclose(mod.fk(q)[0:3, 3], T[0:3, 3], atol=2e-5)
