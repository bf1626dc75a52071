"""The batch entry points of the generated code, built: the vectorised sin/cos and every CasADi operation
against the scalar code, the scalar loop of an unvectorised function, the compile-time variants
(warning-free with -Werror, and agreeing), free parameters, the source hash, CMake and
``--precision single``.

Independent references: mpmath (200 bits) for sin/cos, the scalar C function (CasADi's code generator)
for every other operation and state, docs/codegen.md's rule for the source hash, and the link editor
(``--wrap=pthread_create``) for the threads a CMake-built library starts. Tolerances as in
test_codegen_batch.py: 1e-12 of the largest entry against the single-state function, bit for bit
for everything that must not depend on how a batch is cut.

planar2r (default functions) is exported once per run (``run_once.once``: one export for both pytest-xdist
workers), as are the payload arm and the -ffast-math build; each variant rebuilds a copy of its sources with
``make CFLAGS=...``; the tiny CasADi functions are exported under their own names.
"""
from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

import symkin
from helpers import PAYLOAD_CFLAGS, assert_batch_close, cached_make, export_payload, import_generated  # noqa: E402
from run_once import once
from symkin import toolchain
from symkin.codegen import batch as batch_module
from symkin.codegen import export as ex
from test_codegen_batch import MIN, PLANAR, SEED, WERROR, _c_batch, _c_single, _states

HAVE_CC = ex.find_compiler() is not None and shutil.which("make") is not None
pytestmark = pytest.mark.skipif(not HAVE_CC, reason="no C compiler / make")


@pytest.fixture(scope="module")
def planar2r_out(tmp_path_factory):
    """planar2r (default functions, C and Python) exported once per run (both pytest-xdist workers read it)."""
    return once(tmp_path_factory, "batch-builds-planar2r", lambda folder: ex.export(
        symkin.load("planar2r"), folder / "planar2r", targets=["c", "python"], cflags=WERROR)) / "planar2r"


# ---------------------------------------------------------------------------- sin, cos, every CasADi operation

def _export_function(tmp_path, name, function, cflags=WERROR, targets=("c", "python")):
    """planar2r exported as ``name`` with its "g" replaced by the CasADi ``function`` (input q: 2); the tests
    that call the library through ctypes alone export ``targets=("c",)`` (no extension module to compile)."""
    robot = symkin.load("planar2r")
    robot.function = lambda quantity, **options: function
    out = tmp_path / name
    ex.export(robot, out, targets=list(targets), functions=["g"], name=name, cflags=cflags)
    return out


def _sin_cos_arguments(mpmath):
    rng = np.random.default_rng(SEED + 8)
    k = np.concatenate([np.arange(-300, 300), rng.integers(-2 ** 19, 2 ** 19, 700)])
    near = np.array([float(mpmath.mpf(int(i)) * mpmath.pi / 2) for i in k])   # multiples of pi/2 rounded
    return np.concatenate([
        rng.uniform(-4, 4, 2000), rng.uniform(-400, 400, 1000),
        10.0 ** rng.uniform(-12, 6.2, 1500) * rng.choice([-1, 1], 1500),
        near, np.nextafter(near, np.inf), np.nextafter(near, -np.inf),
        [0.0, -0.0, 5e-324, -5e-324, 1e-310, np.pi / 4, -np.pi / 4, 0.7853981633974484, 1647099.0, -1647099.3,
         1647099.4, 2.0 ** 20 * np.pi, 1e22, -1e300, np.inf, -np.inf, np.nan]])


def test_vector_sin_and_cos_are_within_one_ulp(tmp_path):
    """g(a, b) = (sin a, cos a, sin b, cos 2b) -- sin and cos of one value (one shared reduction) and
    alone -- against mpmath at 200 bits (SymPy requires mpmath, so it is always there) on random and
    adversarial arguments: next to multiples of pi/2, tiny, subnormal, beyond the vector reduction
    (libm then), -0, inf and NaN (through the C API: the module rejects non-finite inputs)."""
    import mpmath
    mpmath.mp.prec = 200
    q = ca.SX.sym("q", 2)
    f = ca.Function("g", [q], [ca.vertcat(ca.sin(q[0]), ca.cos(q[0]), ca.sin(q[1]), ca.cos(2 * q[1]))], ["q"], ["g"])
    lib = ctypes.CDLL(str(_export_function(tmp_path, "trig", f, targets=("c",)) / "libtrig.so"))
    assert lib.trig_batch_lanes() > 1
    x = _sin_cos_arguments(mpmath)
    with np.errstate(all="ignore"):
        _, (got,) = _c_batch(lib, "trig_g", [np.stack([x, x / 2], axis=1)], [(4,)])
    for col in (0, 2):
        assert np.array_equal(np.signbit(got[x == 0, col]), np.signbit(x[x == 0]))      # sin(-0) = -0
    worst = 0.0
    for xi, row in zip(x, got):
        if not np.isfinite(xi):
            assert np.isnan(row).all()
            continue
        X, Y = mpmath.mpf(float(xi)), mpmath.mpf(float(xi / 2))
        cos_x, sin_x = mpmath.cos_sin(X)
        for value, exact in zip(row, (sin_x, cos_x, mpmath.sin(Y), mpmath.cos(2 * Y))):
            if exact == 0:
                assert value == 0
                continue
            e = max(mpmath.frexp(exact)[1] - 1, -1022)      # floor(log2 |exact|), exactly; ulp = 2^(e - 52)
            worst = max(worst, float(mpmath.ldexp(abs(mpmath.mpf(float(value)) - exact), 52 - e)))
    assert worst <= 1.0, worst


def _ops_function():
    q = ca.SX.sym("q", 2)
    a, b = q[0], q[1]
    ops = [a + b, a - b, a * b, a / b, -a, ca.exp(a), ca.log(a), ca.power(a, b), ca.constpow(a, 2.5), ca.sqrt(a),
           ca.sin(a), ca.cos(b), ca.tan(a), ca.asin(a), ca.acos(a), ca.atan(a), a < b, a <= b, a == b, a != b,
           ca.logic_not(a), ca.logic_and(a, b), ca.logic_or(a, b), ca.floor(a), ca.ceil(a), ca.fmod(a, b),
           ca.fabs(a), ca.sign(a), ca.copysign(a, b), ca.if_else(a > 0, b, 2 * a), ca.erf(a), ca.fmin(a, b),
           ca.fmax(a, b), 1 / b, ca.sinh(a), ca.cosh(a), ca.tanh(a), ca.asinh(a), ca.acosh(a), ca.atanh(a),
           ca.atan2(a, b), ca.log1p(a), ca.expm1(a), ca.hypot(a, b), ca.remainder(a, b), a * a, 2 * b]
    # then runs of constant entries (zeros, others) across the tiles of 2, 4 and 8 entries, mixed ones and
    # the partial last tile: a tile of constants is written as one vector into every row (sk_ctile)
    z, c = ca.SX(0.0), ca.SX(1.5)
    ops += [z] * 9 + [c, c, a * b] + [z] * 4 + [ca.SX(-2.0)] * 12 + [a + b, z, c, z]
    return ca.Function("g", [q], [ca.vertcat(*ops)], ["q"], ["g"]), (10, 11)     # rows 10, 11: sin, cos


def _special_pairs():
    v = np.array([0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 2.0, -3.0, 0.75, 1e300, -1e300, 1e-310, np.inf, -np.inf, np.nan])
    a, b = np.meshgrid(v, v)
    return np.stack([a.ravel(), b.ravel()], axis=1)


@pytest.mark.parametrize("variant", ["", "-DSYMKIN_BATCH_LANES=4", "-DSYMKIN_BATCH_LANES=2", "-DSYMKIN_GENERIC_VECTORS"])
def test_every_vectorised_casadi_operation_matches_the_scalar_code(tmp_path, variant):
    """A function using every operation the kernels handle, on all pairs of special values (signed
    zeros, infinities, NaN, huge, subnormal), and constant entries: the batch equals the scalar C bit
    for bit (NaN where it has NaN; every entry written: the outputs start as NaN), sin/cos to 2 ulps
    (<= 1 ulp ours, glibc's <= 1); in every kernel variant."""
    f, trig = _ops_function()
    k = batch_module.kernel(f, "g")
    assert k.simd, k.reason
    used = {f.instruction_id(i) for i in range(f.n_instructions())}
    handled = set(batch_module._VECTOR) | set(batch_module._LANEWISE_1) | set(batch_module._LANEWISE_2) | {
        ca.OP_SIN, ca.OP_COS}
    assert handled - {ca.OP_ASSIGN} <= used, [batch_module._OP_NAMES[o] for o in handled - used]
    out = _export_function(tmp_path, "opsbot", f, f"{WERROR} {variant}".strip(), targets=("c",))
    assert "sk_ctile(r0" in (out / "opsbot_kernels.inc").read_text()
    lib = ctypes.CDLL(str(out / "libopsbot.so"))
    X = _special_pairs()
    rows = f.size1_out(0)
    with np.errstate(all="ignore"):
        _, (got,) = _c_batch(lib, "opsbot_g", [X], [(rows,)])
        (want,) = _c_single(lib, "opsbot_g", [X], [(rows,)])
    rest = np.setdiff1d(np.arange(rows), trig)
    np.testing.assert_array_equal(got[:, rest], want[:, rest])
    t_got, t_want = got[:, trig], want[:, trig]
    np.testing.assert_array_equal(np.isnan(t_got), np.isnan(t_want))
    ok = ~np.isnan(t_want)
    assert (np.abs(t_got - t_want)[ok] <= 2 * np.spacing(np.abs(t_want[ok]))).all()


def test_each_output_value_is_checked_for_not_finite_once():
    """A value written to several output entries (a symmetric matrix: M's two halves) is checked once
    (``nf += w * 0``); every other entry that is not a finite constant is checked, a constant entry not."""
    x = ca.SX.sym("x", 2)
    a, b = x[0] * x[1], x[0] * x[0] + 1
    f = ca.Function("g", [x], [ca.vertcat(a, b, b, a, ca.SX(2.0), x[1] - x[0]), ca.vertcat(b, x[0])], ["x"], ["g", "h"])
    k = batch_module.kernel(f, "g")
    checks = [line.strip() for line in k.body if "nf +=" in line]
    assert len(checks) == len(set(checks)) == 4, checks           # a, b, x1 - x0, x0


def test_the_regressor_kernel_in_casadi_order_equals_the_single_state_function(tmp_path):
    """The regressors' kernels keep CasADi's order (batch.CASADI_ORDER): planar2r's ``regressor`` (C alone,
    -O1), a batch of 2W + 3 states, equals the single-state C function state by state to 1e-12 of the
    largest entry."""
    assert {"regressor", "base_regressor"} <= batch_module.CASADI_ORDER
    robot, out = symkin.load("planar2r"), tmp_path / "planar2r"
    ex.export(robot, out, targets=["c"], functions=["regressor"], cflags="-O1")
    lib = ctypes.CDLL(str(out / "libplanar2r.so"))
    lanes = lib.planar2r_batch_lanes()
    rng = np.random.default_rng(SEED + 11)
    ins = [rng.uniform(-2, 2, (2 * lanes + 3, 2)) for _ in range(3)]
    shape = [robot.function("regressor").size_out(0)]
    rc, (got,) = _c_batch(lib, "planar2r_regressor", ins, shape)
    assert rc == 0
    (want,) = _c_single(lib, "planar2r_regressor", ins, shape)
    for k in range(len(want)):
        assert_batch_close(got[k], want[k], err_msg=f"state {k}")


def test_a_function_with_an_unvectorised_instruction_keeps_the_scalar_loop(tmp_path):
    """A call node (a CasADi function kept out of line) is not vectorised: that function's batch runs the
    single-state function per state (bit for bit), still over threads, still naming its first failing
    state (in the third of 3 chunks) and writing every state."""
    q = ca.SX.sym("q", 2)
    inner = ca.Function("inner", [q], [q[1] / q[0]], {"never_inline": True})
    f = ca.Function("g", [q], [ca.vertcat(inner(q), q[0] + 1, ca.cos(q[1]))], ["q"], ["g"])
    k = batch_module.kernel(f, "g")
    assert not k.simd and "call" in k.reason
    out = _export_function(tmp_path, "callbot", f)
    assert "scalar loop: instruction call is not vectorised" in (out / "callbot_batch.c").read_text()
    m = import_generated(out, "callbot")
    n = 3 * MIN + 5
    X = np.random.default_rng(SEED + 9).uniform(-3, 3, (n, 2))
    X[[int(2.5 * n / 3), n - 2], 0] = 0.0                      # q1 / 0: inf
    buf = np.empty((n, 3))
    with pytest.raises(FloatingPointError, match=f"state {int(2.5 * n / 3)} "):
        m.g(X, threads=3, out=buf)
    lib = ctypes.CDLL(str(out / "libcallbot.so"))
    np.testing.assert_array_equal(buf, _c_single(lib, "callbot_g", [X], [(3,)])[0])
    X32 = np.random.default_rng(SEED + 10).uniform(-3, 3, (2 * MIN + 3, 2)).astype(np.float32)
    np.testing.assert_array_equal(m.g(X32, dtype=np.float32, threads=2),
                                  m.g(X32.astype(np.float64)).astype(np.float32))


# ---------------------------------------------------------------------------- builds: variants, symbols, hash, CMake

def _make(folder, cflags, threads=None, targets=("all",), batch_flags=None):
    """``make TARGETS CFLAGS=...`` (and ``THREADS=...``, ``BATCH_FLAGS=...``) in ``folder``, which must
    succeed: its stderr. Through the run's build cache (helpers.cached_make: the same sources, command
    and compiler as an earlier build copy its libraries and stderr)."""
    cc = ex.find_compiler()
    cmd = ["make", "-s", "-j2", *targets, f"CC={cc}", f"CFLAGS={cflags}", f"PYTHON={sys.executable}"]
    if threads is not None:
        cmd.append(f"THREADS={threads}")
    if batch_flags is not None:
        cmd.append(f"BATCH_FLAGS={batch_flags}")
    return cached_make(folder, cmd, cc)


def _copy_sources(src, dst):
    dst.mkdir()
    for p in src.iterdir():
        if p.suffix in (".c", ".h", ".inc", ".py") or p.name in ("Makefile", "CMakeLists.txt", "README.md"):
            shutil.copy(p, dst / p.name)
    return dst


def _undefined(lib):
    """The symbols a shared library needs from others (without their version: pthread_create@GLIBC_2.34)."""
    out = subprocess.run(["nm", "-D", "-u", str(lib)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1].split("@")[0] for line in out.splitlines() if line.strip()}


VARIANTS = ["-DSYMKIN_BATCH_SCALAR", "-DSYMKIN_NO_DISPATCH", "-DSYMKIN_BATCH_LANES=4", "-DSYMKIN_BATCH_LANES=2",
            "-DSYMKIN_GENERIC_VECTORS", "-DSYMKIN_NO_THREADS", "THREADS=-fopenmp", "CC=clang"]


@pytest.mark.parametrize("variant", VARIANTS)
def test_compile_time_variants_build_warning_free_and_agree(planar2r_out, tmp_path, variant, monkeypatch):
    """The options documented in NAME_batch.c (make CFLAGS=..., THREADS=-fopenmp) and Clang: each
    builds silently with -Werror; the scalar loop gives the single-state bits, the narrower variants
    agree to 1e-12 and keep their invariances (threads, batch size, position: same bits); the
    threading variants give the default build's bits and use what they say (libgomp, no pthreads)."""
    cflags, threads = WERROR, None
    if variant == "CC=clang":
        clang = next((c for c in ("clang", "clang-18", "clang-17", "clang-16", "clang-15", "clang-14")
                      if shutil.which(c)), None)
        if clang is None:
            pytest.skip("no clang")
        monkeypatch.setenv("CC", clang)
    elif variant == "THREADS=-fopenmp":
        threads = "-fopenmp"
        probe = subprocess.run([ex.find_compiler(), "-fopenmp", "-x", "c", "-", "-o", os.devnull],
                               input="#include <omp.h>\nint main(void){return omp_get_num_procs() < 0;}\n",
                               capture_output=True, text=True)
        if probe.returncode != 0:
            pytest.skip("no OpenMP")
    else:
        cflags = f"{WERROR} {variant}"
    var = _copy_sources(planar2r_out, tmp_path / "variant")
    assert _make(var, cflags, threads) == ""
    lib = ctypes.CDLL(str(var / "libplanar2r.so"))
    default_lanes = ctypes.CDLL(str(planar2r_out / "libplanar2r.so")).planar2r_batch_lanes()
    lanes = lib.planar2r_batch_lanes()
    x86 = os.uname().machine == "x86_64"
    if variant == "-DSYMKIN_BATCH_SCALAR":
        assert lanes == 1
    elif variant in ("-DSYMKIN_NO_DISPATCH", "-DSYMKIN_GENERIC_VECTORS") and x86:
        assert lanes == 2                               # no -mavx: the SSE2 (generic: portable) W = 2
    elif variant.startswith("-DSYMKIN_BATCH_LANES"):
        assert lanes == min(int(variant.split("=")[1]), default_lanes)
    else:
        assert lanes == default_lanes
    if shutil.which("nm"):
        assert ("pthread_create" in _undefined(var / "libplanar2r.so")) == (variant not in (
            "-DSYMKIN_NO_THREADS", "THREADS=-fopenmp"))
    if variant == "THREADS=-fopenmp" and shutil.which("ldd"):
        assert "libgomp" in subprocess.run(["ldd", str(var / "libplanar2r.so")], capture_output=True, text=True).stdout
    m0, m1 = import_generated(planar2r_out, "planar2r", "ctypes"), import_generated(var, "planar2r", "ctypes")
    ins = _states(2, 3 * MIN + 5, SEED + 11)            # threads=3 below: 3 chunks
    for key, n_in in PLANAR.items():
        args = ins[:n_in]
        f = getattr(m1, key)
        got = f(*args, threads=3)
        if variant in ("-DSYMKIN_NO_THREADS", "THREADS=-fopenmp"):
            np.testing.assert_array_equal(got, getattr(m0, key)(*args, threads=1), err_msg=key)
            continue
        np.testing.assert_array_equal(f(*args, threads=1), got, err_msg=key)
        picks = range(0, len(args[0]), 97)
        single = np.stack([f(*[a[k] for a in args]) for k in picks])
        if variant == "-DSYMKIN_BATCH_SCALAR":
            np.testing.assert_array_equal(got[list(picks)], single, err_msg=key)
            continue
        for j, k in enumerate(picks):
            assert_batch_close(got[k], single[j], err_msg=f"{key} state {k}")
        for start, size in ((0, 1), (1, 3), (2, 5), (3, 9)):          # position and batch size: same bits
            np.testing.assert_array_equal(f(*[a[start:start + size] for a in args]), got[start:start + size],
                                          err_msg=key)


@pytest.fixture(scope="module")
def payload_out(tmp_path_factory):
    """helpers.PAYLOAD (a payload mass m and a length l left free), C and Python, built with WERROR once per
    run (shared with test_codegen.py)."""
    assert PAYLOAD_CFLAGS == WERROR
    return export_payload(tmp_path_factory)


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_free_parameters_are_shared_by_every_state_of_a_batch(payload_out, backend):
    """p (a payload mass and a length left symbolic) is one vector for the whole batch, in the vector
    kernels as in the single-state functions; float32 and threads included; N = 0 works."""
    m = import_generated(payload_out, "payload", backend)
    assert m.parameter_names == ["m", "l"]
    ins = _states(2, 2 * MIN + 5, SEED + 12)           # threads=2 below: 2 chunks
    p = np.array([1.7, 0.6])
    for key, n_in in PLANAR.items():
        f = getattr(m, key)
        got = f(*ins[:n_in], p, threads=2)
        for k in range(0, len(ins[0]), 37):
            assert_batch_close(got[k], f(*[a[k] for a in ins[:n_in]], p), err_msg=key)
        np.testing.assert_array_equal(f(*ins[:n_in], p, threads=1), got)
        if key != "jacobian_space":        # J_s of a planar arm does not depend on the last link: l, m
            assert not np.array_equal(f(*ins[:n_in], p * 1.1), got)
        x32 = [a.astype(np.float32) for a in ins[:n_in]] + [p.astype(np.float32)]
        np.testing.assert_array_equal(f(*x32, dtype=np.float32),
                                      f(*[a.astype(np.float64) for a in x32]).astype(np.float32))
        assert f(*[a[:0] for a in ins[:n_in]], p).shape == (0,) + got.shape[1:]


def test_the_source_hash_covers_the_batch_sources(planar2r_out, tmp_path):
    """SOURCE_HASH is docs/codegen.md's hash over the .c/.h/.inc files, NAME_batch.c and NAME_kernels.inc
    included (it would differ if the generator left one out); a library built from sources whose kernels
    differ -- as another export's would: one comment added to the .inc, NAME.c sealed with the hash of
    those sources -- is refused by both backends. (The hash is sealed into NAME.c when the export is
    generated: a hand edit of the .inc followed by `make` keeps the old hash and is not detected.)"""
    from test_export_transactions import _source_hash_on_disk
    m = import_generated(planar2r_out, "planar2r", "ctypes")
    assert m.SOURCE_HASH == _source_hash_on_disk(planar2r_out, "planar2r")
    edited = _copy_sources(planar2r_out, tmp_path / "edited")
    with open(edited / "planar2r_kernels.inc", "a") as fh:
        fh.write("/* another kernel generator */\n")
    other = _source_hash_on_disk(edited, "planar2r")
    assert other != m.SOURCE_HASH
    c = (edited / "planar2r.c").read_text()
    assert c.count(m.SOURCE_HASH) == 1
    (edited / "planar2r.c").write_text(c.replace(m.SOURCE_HASH, other))
    # the kernels of this machine alone, as `symkin export` builds them: the hash is in NAME.c, whatever
    # variants NAME_batch.o holds (every variant is built warning-free by the compile-time variants above)
    _make(edited, WERROR, targets=("all", "python"), batch_flags=toolchain.batch_flags(ex.find_compiler(), False))
    for backend in ("extension", "ctypes"):
        with pytest.raises(ImportError, match="built from other sources"):
            import_generated(edited, "planar2r", backend)


CMAKE_CONSUMER = """\
cmake_minimum_required(VERSION 3.13)
project(consumer C)
add_subdirectory(${ROBOT} robot)
add_executable(app app.c)
target_link_libraries(app PRIVATE symkin::planar2r_static)
target_link_options(app PRIVATE "-Wl,--wrap=pthread_create")
"""

# qdd_batch of the states in argv[1] (q, qd, tau: n x 2 each) with argv[2] threads; prints the return code and
# the threads the library started (pthread_create wrapped by the link editor), writes the results to argv[3]
CMAKE_APP = r"""
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include "planar2r.h"
int __real_pthread_create(pthread_t *, const pthread_attr_t *, void *(*)(void *), void *);
static int started = 0;
int __wrap_pthread_create(pthread_t *t, const pthread_attr_t *a, void *(*f)(void *), void *arg) {
  ++started;                                 /* only the calling thread starts threads */
  return __real_pthread_create(t, a, f, arg);
}
int main(int argc, char **argv) {
  FILE *f = argc == 4 ? fopen(argv[1], "rb") : NULL;
  long n, rc;
  double *x, *y;
  if (!f || fread(&n, sizeof n, 1, f) != 1) return 2;
  x = malloc(sizeof(double) * 6 * n);
  y = malloc(sizeof(double) * 2 * n);
  if (!x || !y || fread(x, sizeof(double), 6 * n, f) != (size_t)(6 * n)) return 3;
  fclose(f);
  rc = planar2r_qdd_batch(n, x, x + 2 * n, x + 4 * n, y, atoi(argv[2]));
  printf("%ld %d\n", rc, started);
  f = fopen(argv[3], "wb");
  if (!f || fwrite(y, sizeof(double), 2 * n, f) != (size_t)(2 * n)) return 4;
  fclose(f);
  free(x);
  free(y);
  return 0;
}
"""


@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake")
def test_cmake_builds_link_the_threads(planar2r_out, tmp_path):
    """CMake (add_subdirectory, the static target): threads=3 starts 2 threads (the calling thread takes
    the first chunk), gives the bits of threads=1 and the first failing state (in the second chunk); the
    results equal the make-built library's single-state qdd to 1e-12 (not bit for bit: CMake compiles
    with -O3 -std=c99, where GCC contracts no a * b + c into an FMA)."""
    src = _copy_sources(planar2r_out, tmp_path / "src")
    consumer = tmp_path / "consumer"
    consumer.mkdir()
    (consumer / "CMakeLists.txt").write_text(CMAKE_CONSUMER)
    (consumer / "app.c").write_text(CMAKE_APP)
    build = tmp_path / "build"
    for cmd in (["cmake", "-S", str(consumer), "-B", str(build), f"-DROBOT={src}", "-DCMAKE_BUILD_TYPE=Release",
                 "-DCMAKE_C_FLAGS=-Wall -Wextra -Werror"], ["cmake", "--build", str(build), "-j", "2"]):
        run = subprocess.run(cmd, capture_output=True, text=True)
        assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    n = 3 * MIN + 5
    q, qd, tau = _states(2, n, SEED + 13)
    first = int(1.5 * n / 3)                          # the second chunk; n - 1: the third
    qd[[first, n - 1], 0] = 1e200                     # qd^2 overflows
    with open(tmp_path / "in.bin", "wb") as fh:
        fh.write(np.int64(n).tobytes() + np.concatenate([q.ravel(), qd.ravel(), tau.ravel()]).tobytes())
    results = {}
    for threads in (1, 3):
        run = subprocess.run([str(build / "app"), str(tmp_path / "in.bin"), str(threads), str(tmp_path / "out.bin")],
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        rc, started = map(int, run.stdout.split())
        assert rc == first + 1 and started == threads - 1, (threads, rc, started)
        results[threads] = np.fromfile(tmp_path / "out.bin").reshape(n, 2)
    np.testing.assert_array_equal(results[3], results[1])
    lib = ctypes.CDLL(str(planar2r_out / "libplanar2r.so"))
    picks = [0, 1, MIN + 3, first, n - 2, n - 1]
    want = _c_single(lib, "planar2r_qdd", [q[picks], qd[picks], tau[picks]], [(2,)])[0]
    for j, k in enumerate(picks):
        np.testing.assert_array_equal(np.isfinite(results[3][k]), np.isfinite(want[j]))
        ok = np.isfinite(want[j])
        assert_batch_close(results[3][k][ok], want[j][ok], err_msg=f"state {k}")


def test_a_single_precision_batch_runs_over_threads(tmp_path):
    """--precision single: no kernels (NAME_batch_lanes() is 1, no _f32), a float _batch with threads that
    gives the float single-state function's bits for every state whatever the threads, and names the
    first failing state (in the second of 3 chunks)."""
    out = tmp_path / "single"
    ex.export(symkin.load("planar2r"), out, targets=["c"], functions=["fk", "M", "qdd"], precision="single",
              cflags=WERROR)
    assert not (out / "planar2r_kernels.inc").exists()
    assert "_f32" not in (out / "planar2r.h").read_text()
    lib = ctypes.CDLL(str(out / "libplanar2r.so"))
    assert lib.planar2r_batch_lanes() == 1
    n = 3 * MIN + 7
    q, qd, tau = _states(2, n, SEED + 14)
    first = int(1.5 * n / 3)
    qd[[first, n - 1], 1] = 1e30                      # qd^2 = 1e60 overflows a float
    for key, args, shapes in (("qdd", [q, qd, tau], [(2,)]), ("M", [q], [(2, 2)])):
        results = {}
        for threads in (1, 3, 0):
            rc, (results[threads],) = _c_batch(lib, f"planar2r_{key}", args, shapes, threads, np.float32)
            assert rc == (first + 1 if key == "qdd" else 0), (key, threads, rc)
        np.testing.assert_array_equal(results[3], results[1])
        np.testing.assert_array_equal(results[0], results[1])
        np.testing.assert_array_equal(results[1], _c_single(lib, f"planar2r_{key}", args, shapes, np.float32)[0])


FAST_MATH_CHECK = """
import sys
import numpy as np
from helpers import assert_batch_close, import_generated
from pathlib import Path
folder, backend, n = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
m = import_generated(folder, "planar2r", backend)
assert m.BACKEND == backend, m.BACKEND
rng = np.random.default_rng(int(sys.argv[4]))
q = rng.uniform(-1e3, 1e3, (n, 2))
qd, qdd = rng.uniform(-3, 3, (2, n, 2))
for key, args in (("fk", (q,)), ("M", (q,)), ("tau", (q, qd, qdd))):
    got = getattr(m, key)(*args, threads=2)
    for k in range(0, n, 61):
        assert_batch_close(got[k], getattr(m, key)(*[a[k] for a in args]), err_msg=f"{key} state {k}")
q[n // 2, 1] = -np.inf
try:
    m.fk(q, threads=2)
except ValueError as exc:
    assert str(exc) == f"fk(): q must be finite; q[{n // 2}, 1] is -inf", exc
else:
    raise AssertionError("no ValueError")
print("ok")
"""


@pytest.fixture(scope="module")
def fast_math_out(planar2r_out, tmp_path_factory):
    """planar2r's sources built with ``-O3 -ffast-math`` (warning-free under -Werror), once per run for both
    backends (whichever pytest-xdist worker runs them)."""
    def build(folder):
        assert _make(_copy_sources(planar2r_out, folder / "fast"), f"{WERROR} -O3 -ffast-math",
                     targets=("all", "python")) == ""
    return once(tmp_path_factory, "batch-builds-fast-math", build) / "fast"


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_fast_math_flags_do_not_break_the_batches(fast_math_out, backend):
    """``--cflags -ffast-math`` is allowed: NAME_batch.c keeps IEEE semantics (its sin/cos carry rounding
    errors that reassociation would cancel: without the pragma, batches of angles near 1e3 were off by
    100 %), and a NaN input is still found and named (from the bits, not isfinite()). In a child
    process: GCC links crtfastmath.o into a -ffast-math library, which sets flush-to-zero for the
    whole process that loads it."""
    var = fast_math_out
    tests = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([tests, os.environ.get("PYTHONPATH", "")]))
    run = subprocess.run([sys.executable, "-c", FAST_MATH_CHECK, str(var), backend, str(2 * MIN + 7), str(SEED + 23)],
                         capture_output=True, text=True, env=env)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-3000:]
