"""The exported closed-form IK (``symkin export --functions ik_all``): C that compiles with
-Wall -Wextra -Werror, runs from a plain C program, and gives the Python solver's solutions
(symkin.ik_all) in the same order, to 1e-9 per joint (the C skips the Python solver's Newton
polish, which moves an exact closed-form solution by rounding only); the generated module's
``NAME.ik_all(T)`` (CPython extension and ctypes) gives the same."""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import robot_data
import symkin
from run_once import once
from symkin import cli
from symkin.codegen.ik_all import render_ik_all
from symkin.toolchain import find_compiler

CFLAGS = ["-O3", "-Wall", "-Wextra", "-Werror"]


@pytest.fixture(scope="module")
def cc():
    c = find_compiler()
    if c is None:
        pytest.skip("no C compiler")
    if subprocess.run(["make", "--version"], capture_output=True).returncode != 0:
        pytest.skip("no make")
    return c


def load_module(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def export(spec, out, name=None):
    argv = ["export", spec, "--out", str(out), "--target", "c,python", "--functions", "fk,ik_all",
            "--cflags", " ".join(CFLAGS)]
    if name:
        argv += ["--name", name]
    assert cli.main(argv) == 0


_EXPORTS = {}


def shared_export(tmp_path_factory, spec, name):
    """``export(spec, ..., name)`` once per test run, whatever the number of pytest-xdist workers
    (``run_once.once``; the tests that only read it share the folder)."""
    if (spec, name) not in _EXPORTS:
        _EXPORTS[spec, name] = once(tmp_path_factory, f"ik-all-{name}",
                                    lambda folder: export(spec, folder / "out", name=name)) / "out"
    return _EXPORTS[spec, name]


def targets(robot, count, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    fk = robot.numeric("fk")
    qs = rng.uniform(lo, hi, (count, robot.n))
    return qs, np.array([np.array(fk(q)) for q in qs])


def test_render_is_deterministic_and_documented():
    ur5 = robot_data.load("ur5")
    a, b = render_ik_all(ur5), render_ik_all(ur5)
    assert a == b
    assert "int ur5_ik_all(const double T[16], double q[48]);" in a["h"]
    assert "row-major" in a["h"] and "Do not edit" in a["c"] and "three parallel axes" in a["c"]
    assert a["needs"] == []                      # exact geometry: no FK inside


@pytest.mark.parametrize("name, free", [("ur5", None), ("puma560", None), ("panda", "q7"), ("planar2r", None)])
def test_exported_ik_all_equals_the_solver(name, free, cc, tmp_path_factory, monkeypatch):
    out = shared_export(tmp_path_factory, name, f"{name}x")
    monkeypatch.syspath_prepend(str(out))
    mod = load_module(out / f"{name}x.py", f"{name}x")
    assert mod.BACKEND == "extension" and mod.ik_all_free_joints == ([6] if free else [])
    robot = robot_data.load(name)
    qs, Ts = targets(robot, 300, seed=21)
    for q, T in zip(qs, Ts):
        if free:
            v = q[robot.joint_names.index(free)]
            want = symkin.ik_all(robot, T, free={free: v}).solutions
            got = mod.ik_all(T, [v])
        else:
            want = symkin.ik_all(robot, T).solutions
            got = mod.ik_all(T)
        assert got.shape == want.shape and np.abs(got - want).max(initial=0) < 1e-9
    if robot.n == 6 and name != "planar2r":
        # at and near the wrist singularity (q5 = 0, 1e-9): the same solutions, none lost
        # (tests/test_ik_singular.py checks 2,000 targets per arm on the same C)
        for q in qs[:40]:
            for q5 in (0.0, 1e-9):
                q = q.copy()
                q[4] = q5
                T = np.array(robot.numeric("fk")(q))
                want = symkin.ik_all(robot, T).solutions
                got = mod.ik_all(T)
                assert len(got) >= 1 and got.shape == want.shape and np.abs(got - want).max() < 1e-9, (q, got, want)
    # the batch form, padded with NaN
    if free:
        vals = qs[:, 6:7]
        Q, count = mod.ik_all(Ts, vals)
        singles = [mod.ik_all(T, v) for T, v in zip(Ts, vals)]
    else:
        Q, count = mod.ik_all(Ts)
        singles = [mod.ik_all(T) for T in Ts]
    assert Q.shape == (300, 8, robot.n) and count.dtype == np.int64
    for k, s in enumerate(singles):
        assert count[k] == len(s) and np.array_equal(Q[k, :count[k]], s) and np.isnan(Q[k, count[k]:]).all()
    # within the limits only
    T = Ts[0]
    args = (T, qs[0, 6:7]) if free else (T,)
    inside = mod.ik_all(*args, within_limits=True)
    assert np.all((inside >= mod.lower) & (inside <= mod.upper))
    # bad input
    with pytest.raises(ValueError, match="rigid transform"):
        mod.ik_all(np.full((4, 4), np.nan), *args[1:])
    with pytest.raises(ValueError, match="shape"):
        mod.ik_all(np.eye(3), *args[1:])


def test_c_program_without_python(cc, tmp_path, tmp_path_factory):
    """The C of the ``ur5x`` export (``--name ur5x``, shared with the Python tests) in a C program."""
    out = shared_export(tmp_path_factory, "ur5", "ur5x")
    ur5 = robot_data.load("ur5")
    _, Ts = targets(ur5, 20, seed=4)
    rows = ",\n".join("{" + ", ".join(repr(float(v)) for v in T.ravel()) + "}" for T in Ts)
    (tmp_path / "main.c").write_text(f"""#include <math.h>
#include <stdio.h>
#include "ur5x.h"
static const double targets[{len(Ts)}][16] = {{ {rows} }};
int main(void) {{
  double q[UR5X_IK_ALL_MAX * UR5X_N];
  int k, i;
  for (k = 0; k < {len(Ts)}; ++k) {{
    int n = ur5x_ik_all(targets[k], q);
    printf("%d", n);
    for (i = 0; i < n * UR5X_N; ++i) printf(" %.17g", q[i]);
    printf("\\n");
  }}
  {{
    double bad[16] = {{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}};
    bad[3] = NAN;
    printf("%d\\n", ur5x_ik_all(bad, q));
    bad[3] = 0.0; bad[0] = 1.1;          /* not orthonormal */
    printf("%d\\n", ur5x_ik_all(bad, q));
    bad[0] = 1.0; bad[3] = 5.0;          /* out of reach */
    printf("%d\\n", ur5x_ik_all(bad, q));
  }}
  return 0;
}}
""")
    exe = tmp_path / "demo"
    proc = subprocess.run([cc, *CFLAGS, "-I", str(out), "-o", str(exe), str(tmp_path / "main.c"), str(out / "ur5x.c"),
                           str(out / "ur5x_ik_all.c"), "-lm"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    for line, T in zip(lines, Ts):
        vals = line.split()
        q = np.array([float(v) for v in vals[1:]]).reshape(int(vals[0]), 6)
        assert np.abs(q - symkin.ik_all(ur5, T).solutions).max() < 1e-9
    assert lines[-3:] == ["-1", "-1", "0"]


def test_ctypes_fallback(cc, tmp_path_factory):
    out = shared_export(tmp_path_factory, "puma560", "puma560x")
    code = ("import json, numpy as np, puma560x as m; "
            "T = m.fk(np.array([0.3, 0.2, -0.5, 0.4, 0.6, -0.1])); "
            "print(json.dumps([m.BACKEND, m.ik_all(T).tolist(), m.ik_all(np.stack([T, T]))[1].tolist()]))")
    env = dict(os.environ, SYMKIN_BACKEND="ctypes", PYTHONPATH=str(out))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=str(out))
    assert proc.returncode == 0, proc.stderr
    backend, sols, counts = json.loads(proc.stdout)
    puma = robot_data.load("puma560")
    want = symkin.ik_all(puma, np.array(puma.numeric("fk")([0.3, 0.2, -0.5, 0.4, 0.6, -0.1]))).solutions
    assert backend == "ctypes" and np.abs(np.array(sols) - want).max() < 1e-9 and counts == [len(want)] * 2


NEARLY_PUMA = """name: nearly_puma
convention: poe
home: {xyz: [0.4521, -0.15005, 0.5018], rpy: [0, 0, 0]}
joints:
  - {name: q1, type: revolute, axis: [0, 0, 1], point: [0, 0, 0]}
  - {name: q2, type: revolute, axis: [0, -1, 0], point: [0, 0, 0]}
  - {name: q3, type: revolute, axis: [0, -1, 0], point: [0.4318, 0, 0]}
  - {name: q4, type: revolute, axis: [0, 0, 1], point: [0.4521, -0.15005, 0]}
  - {name: q5, type: revolute, axis: [0, -1, 0], point: [0.4521, 0, 0.4318]}
  - {name: q6, type: revolute, axis: [0, 0, 1], point: [0.45210002, -0.15005, 0]}
"""


def test_geometry_structured_only_to_its_rounding_is_polished(cc, tmp_path, monkeypatch):
    """The last axis 2e-8 m off the wrist centre: the C adds Newton steps (NAME_fk, NAME_jacobian_body)."""
    spec = tmp_path / "nearly_puma.yaml"
    spec.write_text(NEARLY_PUMA)
    robot = symkin.load(str(spec))
    texts = render_ik_all(robot)
    assert texts["needs"] == ["fk", "jacobian"] and "ik_all_polish_" in texts["c"]
    out = tmp_path / "out"
    export(str(spec), out)
    assert "nearly_puma_jacobian_body" in (out / "nearly_puma.h").read_text()
    monkeypatch.syspath_prepend(str(out))
    mod = load_module(out / "nearly_puma.py", "nearly_puma")
    qs, Ts = targets(robot, 100, seed=9)
    fk = robot.numeric("fk")
    for q, T in zip(qs, Ts):
        want = symkin.ik_all(robot, T).solutions
        got = mod.ik_all(T)
        assert got.shape == want.shape and np.abs(got - want).max() < 1e-9
        assert all(np.abs(np.array(fk(s)) - T).max() < 1e-9 for s in got)


def test_export_errors(tmp_path, capsys):
    spec = tmp_path / "offset.yaml"
    spec.write_text("name: offset\nconvention: dh\njoints:\n"
                    + "".join(f"  - {{name: q{i}, type: revolute, a: 0.1, alpha: 0.3, d: 0.2, theta: 0}}\n"
                              for i in range(1, 7)))
    assert cli.main(["export", str(spec), "--out", str(tmp_path / "o"), "--functions", "ik_all"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --functions ik_all: no closed-form IK for offset") and err.count("\n") == 1
    assert not (tmp_path / "o").exists()
