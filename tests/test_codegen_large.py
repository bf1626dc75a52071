"""The C wrappers and large functions. Functions above ``symkin.codegen.c.LARGE_FUNCTION`` SX
instructions are marked ``SYMKIN_LARGE`` in ``NAME.c`` and ``SK_LARGE`` in the vector kernels (GCC
compiles them at -O1, docs/codegen.md), the others not, and the marked C compiles warning-free (the
threshold lowered so that a small arm has both kinds). A symmetric output (``M``) has its non-finite
check read the upper triangle only."""
from __future__ import annotations

import re
import shutil
import subprocess

import pytest

import symkin
from symkin.codegen import c as c_target
from symkin.codegen import export as ex


def test_large_functions_are_marked_and_compile(monkeypatch, tmp_path):
    robot = symkin.load("planar2r")
    ops = {k: robot.function(k).n_instructions() for k in ("M", "tau", "qdd")}
    threshold = sorted(ops.values())[1]              # the largest of the three above it, the others not
    monkeypatch.setattr(c_target, "LARGE_FUNCTION", threshold)
    files = ex.render_files(robot, targets=["c"], functions=list(ops))
    source, kernels = files["planar2r.c"], files["planar2r_kernels.inc"]
    marked = set(re.findall(r"/\* planar2r_cs_(\w+):[^\n]*\*/\nSYMKIN_LARGE static int casadi_f\d+\(", source))
    assert marked == {k for k, n in ops.items() if n > threshold} and len(marked) == 1
    assert set(re.findall(r"SK_LARGE SK_TARGET static int SK_ID\(k_(\w+)\)", kernels)) == marked
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    proc = subprocess.run([cc, "-O3", "-Wall", "-Wextra", "-Werror", "-c", "planar2r.c"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_a_symmetric_output_is_checked_on_its_upper_triangle():
    robot = symkin.load("planar2r")
    source = ex.render_files(robot, targets=["c"], functions=["M", "tau"])["planar2r.c"]
    assert "planar2r_not_finite_upper_(M, 2)" in source and "planar2r_not_finite_(tau, 2)" in source
    alone = ex.render_files(robot, targets=["c"], functions=["tau"])["planar2r.c"]
    assert "not_finite_upper_" not in alone       # no unused static helper (-Werror builds)
