"""The C wrappers and large functions. A function above ``symkin.codegen.c.LARGE_FUNCTION`` SX
instructions is written to a translation unit of its own, ``NAME_<key>.c`` (make -j compiles the units
side by side), its body marked ``SYMKIN_LARGE`` (GCC compiles it at -Og, docs/codegen.md) and its vector
kernel compiled only with ``-DSYMKIN_BATCH_LARGE``; the others stay in ``NAME.c``, unmarked (the
threshold lowered so that a small arm has both kinds). Built with -Werror, with and without the macro:
every function against CasADi's own evaluation of the robot's function, and the large one's entry point
is not exported from the shared library; the large body is cut into pieces (:mod:`symkin.codegen.pieces`,
the piece size lowered). A symmetric output (``M``) has its non-finite check read the
upper triangle only."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import symkin
from helpers import import_generated
from symkin.codegen import c as c_target
from symkin.codegen import pieces
from symkin.codegen import export as ex


def _make(folder, cflags):
    cmd = ["make", "-s", "-j2", "all", f"CC={ex.find_compiler()}", f"CFLAGS={cflags}", f"PYTHON={sys.executable}"]
    run = subprocess.run(cmd, cwd=folder, capture_output=True, text=True)
    assert run.returncode == 0 and run.stderr == "", run.stderr[-3000:]


def test_large_functions_are_units_of_their_own_and_agree(monkeypatch, tmp_path):
    """aba_derivatives is the large one (its C forms the M^-1 products in NAME.c's loop: the unit holds
    CasADi's part, the wrapper the rest); M, tau and qdd stay in NAME.c."""
    robot = symkin.load("planar2r")
    small = ("M", "tau", "qdd")
    ops = {k: robot.function(k).n_instructions() for k in small}
    monkeypatch.setattr(c_target, "LARGE_FUNCTION", max(ops.values()))
    monkeypatch.setattr(c_target, "ZERO_FILL", 1)      # fk's structural zeros (its last row, the planar ones)
    monkeypatch.setattr(pieces, "STATEMENTS", 40)      # the large body in several pieces
    keys = ["fk"] + list(small) + ["aba_derivatives"]
    files = ex.render_files(robot, targets=["c", "python"], functions=keys)
    large = "aba_derivatives"
    source, kernels, unit = files["planar2r.c"], files["planar2r_kernels.inc"], files[f"planar2r_{large}.c"]
    assert [f for f in files if re.fullmatch(r"planar2r_(M|tau|qdd|aba_derivatives)\.c", f)] == [f"planar2r_{large}.c"]
    assert re.search(rf"/\* planar2r_cs_{large}:[^\n]*\*/\nSYMKIN_LARGE static int casadi_f\d+\(", unit)
    assert re.search(rf"^SYMKIN_UNIT int planar2r_cs_{large}\(", unit, re.M)
    cut = re.findall(r"SYMKIN_LARGE static __attribute__\(\(noinline\)\) void casadi_f0_(\d+)\(", unit)
    assert len(cut) >= 3 and cut == [str(k) for k in range(len(cut))] and "!=0) res[" not in unit
    # the same pieces with fused multiply-adds, run where the CPU has FMA (the build below, on x86-64 with FMA)
    fma = re.findall(r"SYMKIN_LARGE SYMKIN_FMA_TARGET static __attribute__\(\(noinline\)\) void casadi_f0_fma_(\d+)\(", unit)
    assert fma == cut and unit.count("SYMKIN_FMA(") > 3 and "if (SYMKIN_HAS_FMA) {" in unit
    assert "SYMKIN_LARGE static" not in source and f"planar2r_cs_{large}_" not in source
    assert re.search(rf"^SYMKIN_UNIT int planar2r_cs_{large}\([^)]*\);$", source, re.M)
    assert f"#if SK_BATCH_LARGE\nSK_LARGE SK_TARGET static int SK_ID(k_{large})(" in kernels
    assert set(re.findall(r"SK_LARGE SK_TARGET static int SK_ID\(k_(\w+)\)", kernels)) == {large}
    assert files["Makefile"].count(f"planar2r_{large}.o") == 1
    # fk's zeros: one memset in its wrapper, no store of them in CasADi's code; M (dense) has neither
    from symkin.codegen import catalog
    zeros = c_target.zero_entries(catalog.collect(robot, ["fk"])[0].c_function("fk"))[0]    # row-major, as the C
    assert len(zeros) >= 4 and "memset(T_world_tool, 0, 16 * sizeof(double));" in source
    assert source.count("memset(") == 1
    fk_body = source[source.index("/* planar2r_cs_fk:"):]
    fk_body = fk_body[:fk_body.index("\n}\n")]
    stored = {int(i) for i in re.findall(r"res\[0\]\[(\d+)\]=", fk_body)}
    assert stored == set(range(16)) - set(zeros)
    if ex.find_compiler() is None or shutil.which("make") is None:
        pytest.skip("no C compiler / make")
    rng = np.random.default_rng(25)
    q, qd, qdd = (rng.uniform(-1, 1, (9, 2)) for _ in range(3))
    args = {"fk": (q,), "M": (q,), "tau": (q, qd, qdd), "qdd": (q, qd, qdd), large: (q, qd, qdd)}

    def reference(key, *x):
        out = robot.function(key)(*x)
        return [np.asarray(o.full()) for o in out] if isinstance(out, (list, tuple)) else [np.asarray(out.full())]
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    _make(tmp_path, "-O0 -Wall -Wextra -Werror")          # -O0: the compile is most of the test
    m = import_generated(tmp_path, "planar2r", "ctypes")
    for key in keys:
        batch = getattr(m, key)(*args[key])
        batch = batch if isinstance(batch, tuple) else (batch,)
        for k in range(len(q)):
            x = [a[k] for a in args[key]]
            single = getattr(m, key)(*x)
            single = single if isinstance(single, tuple) else (single,)
            for got, b, want in zip(single, batch, reference(key, *x)):
                want = want.reshape(np.shape(got))
                np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13, err_msg=key)
                np.testing.assert_allclose(b[k], want, rtol=1e-12, atol=1e-12, err_msg=key)
    if shutil.which("nm"):
        symbols = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / "libplanar2r.so")],
                                 capture_output=True, text=True, check=True).stdout
        assert f"planar2r_{large}_batch" in symbols and "planar2r_cs_" not in symbols
    # the large kernel, asked for, compiles warning-free (its code is the kernels' of every other function)
    check = subprocess.run([ex.find_compiler(), "-fsyntax-only", "-Wall", "-Wextra", "-Werror", "-DSYMKIN_BATCH_LARGE",
                            "planar2r_batch.c"], cwd=tmp_path, capture_output=True, text=True)
    assert check.returncode == 0, check.stderr[-3000:]


def test_a_symmetric_output_is_checked_on_its_upper_triangle():
    robot = symkin.load("planar2r")
    source = ex.render_files(robot, targets=["c"], functions=["M", "tau"])["planar2r.c"]
    assert "planar2r_not_finite_upper_(M, 2)" in source and "planar2r_not_finite_(tau, 2)" in source
    alone = ex.render_files(robot, targets=["c"], functions=["tau"])["planar2r.c"]
    assert "not_finite_upper_" not in alone       # no unused static helper (-Werror builds)


def test_the_c_only_parts_of_aba_derivatives_are_built_for_the_c_alone(monkeypatch):
    """aba_derivatives' C-only CasADi parts (X_q, X_qd, Minv: the C forms -Minv X in a loop) are built when
    the C writer asks for them, once; the CasADi, JAX and PyTorch exports never build them."""
    from symkin.codegen import catalog
    robot = symkin.load("planar2r")
    built = []

    def parts(robot, **opts):
        built.append(opts)
        return real(robot, **opts)
    real = catalog.C_PARTS["aba_derivatives"]
    monkeypatch.setitem(catalog.C_PARTS, "aba_derivatives", parts)
    files = ex.render_files(robot, targets=["casadi", "jax", "torch"], functions=["tau", "aba_derivatives"])
    assert "planar2r_aba_derivatives.casadi" in files and built == []
    e = catalog.collect(robot, ["aba_derivatives"])[0]
    assert built == []
    first = e.minv_parts
    assert e.minv_parts is first and len(built) == 1
    # the parts come from the export's own aba_derivatives: an option given at its default is one build
    assert robot.function("aba_derivatives", friction=True, method="auto") is e.function
    assert robot.function("tau", friction=True) is robot.function("tau")
    assert robot.function("tau", friction=False) is not robot.function("tau")
    source = ex.render_files(robot, targets=["c"], functions=["aba_derivatives"])["planar2r.c"]
    assert len(built) == 2 and "planar2r_minus_minv_times_" in source
    # the parts' products are the function's outputs (the C's loop forms the same -Minv X)
    rng = np.random.default_rng(7)
    x = [rng.uniform(-1, 1, 2) for _ in range(3)]
    X1, X2, Mi = (np.asarray(o.full()) for o in first(*x))
    want = [np.asarray(o.full()) for o in robot.function("aba_derivatives")(*x)]
    for got, w in zip((-Mi @ X1, -Mi @ X2, Mi), want):
        np.testing.assert_allclose(got, w, rtol=1e-13, atol=1e-13)


def _run_statements(lines, inputs):
    """The slots after CasADi-style statements ``  aN=EXPR;`` (EXPR: products, sums, differences, constants,
    ``SYMKIN_FMA(p,q,r)``), in exact rational arithmetic (so that a fused multiply-add and the product and
    sum it replaces give the same value)."""
    from fractions import Fraction
    slots = {k: Fraction(v) for k, v in inputs.items()}
    env = {"fma": lambda p, q, r: p * q + r, "F": Fraction, "s": slots}
    for ln in lines:
        m = re.fullmatch(r"  a(\d+)=(.*);", ln)
        expr = re.sub(r"\ba(\d+)\b", lambda v: f"s[{int(v.group(1))}]", m.group(2).replace("SYMKIN_FMA(", "fma("))
        expr = re.sub(r"(?<![\w\[])(\d+\.\d*(?:e[+-]?\d+)?)", r"F('\1')", expr)
        slots[int(m.group(1))] = eval(expr, env)          # the test's own statements, not user text
    return slots


def test_fused_multiply_adds_replace_exactly_the_products_read_once_by_a_sum():
    """pieces.fuse: a product whose one read is a sum or difference of the same piece becomes that statement's
    SYMKIN_FMA (negative constants negated in parentheses); a product read twice, one whose operand is
    overwritten before the sum, one that lives after the piece, and a sum of a value with itself are left
    alone; the piece's values are the same in exact arithmetic."""
    piece = ["  a0010=(a0001*a0002);", "  a0011=(a0003-a0010);",           # x - P Q
             "  a0012=(a0001*-2.);", "  a0013=(a0012-a0004);",               # P Q - y, P a negative constant
             "  a0014=(a0002*a0003);", "  a0015=(-1.5000000000000000e+00-a0014);",   # x - P Q, x a constant
             "  a0016=(a0001*a0004);", "  a0017=(a0016+a0016);",             # read twice: not fused
             "  a0018=(a0002*a0004);", "  a0002=(a0001+a0003);", "  a0019=(a0018+a0001);",  # operand overwritten
             "  a0020=(a0003*a0004);",                                       # live after the piece
             "  a0021=(a0001*a0003);", "  a0022=(a0004+a0021);"]             # x + P Q
    fused = pieces.fuse(piece, live_out={20})
    assert "  a0011=SYMKIN_FMA(-(a0001),a0002,a0003);" in fused
    assert "  a0013=SYMKIN_FMA(a0001,-2.,-(a0004));" in fused
    assert "  a0015=SYMKIN_FMA(-(a0002),a0003,-1.5000000000000000e+00);" in fused
    assert "  a0022=SYMKIN_FMA(a0001,a0003,a0004);" in fused
    assert {"  a0016=(a0001*a0004);", "  a0018=(a0002*a0004);", "  a0020=(a0003*a0004);"} <= set(fused)
    assert len(fused) == len(piece) - 4
    inputs = {1: 0.3, 2: -1.25, 3: 2.5, 4: 0.7}
    before, after = _run_statements(piece, inputs), _run_statements(fused, inputs)
    for slot in (2, 11, 13, 15, 17, 19, 20, 22):
        assert after[slot] == before[slot], slot
    # CasADi names its slots with as many digits as it needs (a005 in a function of fewer than 1,000 slots)
    short = [re.sub(r"\ba00(\d\d)\b", r"a0\1", ln) for ln in piece]
    assert pieces.fuse(short, live_out={20}) == [re.sub(r"\ba00(\d\d)\b", r"a0\1", ln) for ln in fused]
