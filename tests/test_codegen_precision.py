"""``symkin export --precision single``: float C for microcontrollers.

The float library is compared with the double-precision CasADi functions on seeded random
states (normwise relative error per state, :mod:`symkin.codegen.precision`). Bounds: about ten
times the maxima bench/bench_precision.py measured over 10,000 states (fk, M ~5e-7, tau ~5e-6,
qdd ~1e-4 on panda, whose mass matrix is the worse conditioned); float's epsilon is 1.2e-7, so
an error below 1e-9 somewhere would mean the library computes in double after all.
"""
from __future__ import annotations

import shutil
import subprocess

import pytest

import symkin
from symkin.cli import main
from symkin.codegen import export as ex
from symkin.codegen.precision import accuracy

HAVE_CC = ex.find_compiler() is not None and shutil.which("make") is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler / make")
BOUNDS = {"fk": 5e-6, "M": 5e-6, "tau": 5e-5, "qdd": 2e-3}
# -Wdouble-promotion: no float is silently widened to double anywhere in the generated C
STRICT = "-O2 -std=c99 -Wall -Wextra -Werror -Wdouble-promotion"


@needs_cc
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_single_precision_library_is_float_and_accurate(name, tmp_path):
    robot = symkin.load(name)
    out = tmp_path / name
    ex.export(robot, out, targets=["c"], functions=list(BOUNDS), precision="single", cflags=STRICT,
              warn=lambda m: None)
    header = (out / f"{name}.h").read_text()
    assert f"int {name}_fk(const float *q, float *T_world_tool);" in header
    assert f"long {name}_qdd_batch(long n_states, const float *q, const float *qd, const float *tau, float *qdd, " \
        "int threads);" in header
    assert "_batch_f32" not in header                  # the float variants of a double export only
    if shutil.which("nm"):
        undefined = set(subprocess.run(["nm", "-u", str(out / f"lib{name}.a")], capture_output=True, text=True,
                                       check=True).stdout.split())
        assert undefined & {"sinf", "cosf", "sincosf"}
        assert not undefined & {"sin", "cos", "sincos", "sqrt", "atan2", "pow"}     # no double libm call
    errors = accuracy(robot, out / f"lib{name}.so", tuple(BOUNDS), count=300, seed=7)
    for key, bound in BOUNDS.items():
        assert errors[key].max() < bound, (key, errors[key].max())
        assert errors[key].max() > 1e-9, key       # rounded to float: not double in disguise


@needs_cc
def test_single_precision_of_a_floating_base(tmp_path):
    """The accuracy of a free-flyer robot's float library (tests/helpers.py's hopper): states of nq = 9 entries
    (unit quaternions) and nv = 8 velocities; they had n = 8 entries (no quaternion), and the CasADi
    function refused them."""
    from helpers import HOPPER
    spec = tmp_path / "hopper.yaml"
    spec.write_text(HOPPER)
    robot = symkin.load(str(spec))
    out = tmp_path / "f"
    ex.export(robot, out, targets=["c"], functions=list(BOUNDS), precision="single", cflags=STRICT,
              warn=lambda m: None)
    errors = accuracy(robot, out / "libhopper.so", tuple(BOUNDS), count=200, seed=3)
    for key, bound in BOUNDS.items():
        assert 1e-9 < errors[key].max() < bound, (key, errors[key].max())


@pytest.mark.parametrize("argv, message", [
    (["--target", "c,python"], "--precision single is for the C target"),
    (["--target", "c", "--functions", "fk,ik"], "ik are generated in double precision only"),
])
def test_single_precision_refuses_what_it_cannot_do(argv, message, tmp_path, capsys):
    code = main(["export", "planar2r", "--out", str(tmp_path / "o"), "--precision", "single", "--no-build", *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_double_is_the_default_and_single_changes_only_the_c_number_type():
    robot = symkin.load("planar2r")
    double = ex.render_files(robot, targets=["c"], functions=["fk", "M"])
    single = ex.render_files(robot, targets=["c"], functions=["fk", "M"], precision="single")
    assert "const double *q" in double["planar2r.h"] and "float" not in double["planar2r.c"].split("symkin wrappers")[1]
    assert "const float *q" in single["planar2r.h"] and "#include <tgmath.h>" in single["planar2r.c"]
    assert set(single) == set(double) - {"planar2r_kernels.inc"}      # no vector kernels in float
    assert "_batch_f32(" in double["planar2r.h"] and "_batch_f32" not in single["planar2r.h"]
