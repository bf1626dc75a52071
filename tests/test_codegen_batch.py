"""The batch entry points of the generated code: vector kernels (NAME_batch.c, NAME_kernels.inc) and threads.

Independent references: the single-state C function (CasADi's own code generator) on each state,
the float64 batch for the float32 variant, /proc/self/task for the threads that run, and a
ctypes.PyDLL call (which holds the GIL) as the control of the GIL check.

Tolerances: a batch result equals the single-state one to 1e-12 of the result's largest entry
(``helpers.assert_batch_close``; observed ~1e-15: the kernels run CasADi's instructions in CasADi's
order, only their sin/cos (<= 1 ulp instead of libm's <= 0.6) and FMA contraction differ).
Everything that must not depend on how a batch is cut -- thread count, batch size, position in a
block, a NaN in a neighbour -- is compared bit for bit.

One ur5 export (the default functions and the multi-output ``rnea_derivatives`` and
``aba_derivatives``) serves every test here; test_codegen_batch_builds.py covers the vector sin/cos,
every CasADi operation, the compile-time variants, free parameters, the source hash, CMake and
``--precision single``.
"""
from __future__ import annotations

import ctypes
import os
import re
import shutil
import threading

import numpy as np
import pytest

from helpers import UR5_CFLAGS, UR5_WITH_DERIVATIVES, assert_batch_close, export_ur5, import_generated  # noqa: E402
from symkin.codegen import batch as batch_module
from symkin.codegen import export as ex
from test_codegen_ships import declared, defined_globals

SEED = 20261217
WERROR = "-O2 -Wall -Wextra -Werror"
HAVE_CC = ex.find_compiler() is not None and shutil.which("make") is not None
pytestmark = pytest.mark.skipif(not HAVE_CC, reason="no C compiler / make")
MIN = batch_module.MIN_PER_THREAD          # a thread gets at least this many states
#: the module functions and how many of (q, qd, qdd-or-tau) they take
CALLS = {"fk": 1, "jacobian_base": 1, "jacobian_space": 1, "jacobian_body": 1, "M": 1, "C": 2, "g": 1,
         "tau": 3, "qdd": 3, "rnea_derivatives": 3, "aba_derivatives": 3}
PLANAR = {k: v for k, v in CALLS.items() if k not in ("rnea_derivatives", "aba_derivatives")}


def _states(n_dof, k, seed):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-2 * np.pi, 2 * np.pi, (k, n_dof)), rng.uniform(-3, 3, (k, n_dof)),
            rng.uniform(-3, 3, (k, n_dof))]


def _tuple(result):
    return result if isinstance(result, tuple) else (result,)


def _assert_same_bits(got, want, err_msg=""):
    for g, w in zip(_tuple(got), _tuple(want), strict=True):
        np.testing.assert_array_equal(g, w, err_msg=err_msg)


def _c_batch(lib, cname, inputs, out_shapes, threads=1, dtype=np.float64, suffix="_batch"):
    """``cname_batch(n_states, in..., out..., threads)`` through ctypes: ``(return code, outputs)``;
    the outputs start as NaN, so that an entry left unwritten shows."""
    f = getattr(lib, cname + suffix)
    f.restype = ctypes.c_long
    f.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * (len(inputs) + len(out_shapes)) + [ctypes.c_int]
    ins = [np.ascontiguousarray(a, dtype=dtype) for a in inputs]
    n = len(ins[0])
    outs = [np.full((n,) + tuple(s), np.nan, dtype=dtype) for s in out_shapes]
    rc = f(n, *[a.ctypes.data for a in ins], *[o.ctypes.data for o in outs], threads)
    return rc, outs


def _c_single(lib, cname, inputs, out_shapes, dtype=np.float64):
    """``cname(in..., out...)`` on each state through ctypes: the stacked outputs."""
    f = getattr(lib, cname)
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_void_p] * (len(inputs) + len(out_shapes))
    outs = [np.empty((len(inputs[0]),) + tuple(s), dtype=dtype) for s in out_shapes]
    for k in range(len(inputs[0])):
        row = [np.ascontiguousarray(a[k], dtype=dtype) for a in inputs]
        f(*[a.ctypes.data for a in row], *[o[k].ctypes.data for o in outs])
    return outs


def _tasks():
    return len(os.listdir("/proc/self/task"))


def _background(call):
    """Run ``call`` in a Python thread, started before this returns."""
    ready = threading.Event()

    def run():
        ready.set()
        call()

    t = threading.Thread(target=run)
    t.start()
    ready.wait()
    return t


@pytest.fixture(scope="module")
def ur5_out(tmp_path_factory):
    return export_ur5(tmp_path_factory, UR5_WITH_DERIVATIVES, cflags=UR5_CFLAGS)[0]


@pytest.fixture(scope="module")
def ur5_lib(ur5_out):
    return ctypes.CDLL(str(ur5_out / "libur5.so"))


@pytest.fixture(scope="module")
def lanes(ur5_lib):
    return ur5_lib.ur5_batch_lanes()


@pytest.fixture(scope="module")
def ur5_mods(ur5_out):
    mods = {b: import_generated(ur5_out, "ur5", b) for b in ("extension", "ctypes")}
    assert {b: m.BACKEND for b, m in mods.items()} == {"extension": "extension", "ctypes": "ctypes"}
    return mods


# ---------------------------------------------------------------------------- kernels, accuracy, invariance

def test_every_exported_function_has_a_vector_kernel(ur5_out):
    text = (ur5_out / "ur5_batch.c").read_text()
    kernels = (ur5_out / "ur5_kernels.inc").read_text()
    assert "scalar loop:" not in text
    for key in CALLS:
        assert re.search(rf"^/\* {key}: [1-9]\d* vector operations \*/$", kernels, re.M), key


def test_the_cpu_variant_is_the_widest_it_supports(lanes):
    assert lanes in (2, 4, 8)
    try:
        with open("/proc/cpuinfo") as fh:
            flags = set(re.search(r"^flags\s*:(.*)$", fh.read(), re.M).group(1).split())
    except (OSError, AttributeError):
        pytest.skip("no /proc/cpuinfo flags")
    if os.uname().machine == "x86_64":
        assert lanes == (8 if {"avx512f", "avx512dq"} <= flags else 4 if {"avx2", "fma"} <= flags else 2)


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_batches_equal_the_single_state_functions(ur5_mods, lanes, backend):
    """Every function (the multi-output ones too), batch sizes 1, W - 1, W, W + 1 and 2W + 3: each state
    equals the single-state C function to 1e-12 of the largest entry, and the same state gives the same
    bits wherever it sits in a batch of any size."""
    m = ur5_mods[backend]
    ins = _states(6, 2 * lanes + 3, SEED)
    for key, n_in in CALLS.items():
        f = getattr(m, key)
        whole = _tuple(f(*ins[:n_in]))
        for k in range(len(ins[0])):
            single = _tuple(f(*[a[k] for a in ins[:n_in]]))
            for w, s in zip(whole, single, strict=True):
                assert_batch_close(w[k], s, err_msg=f"{key} state {k}")
        for size in sorted({1, lanes - 1, lanes, lanes + 1}):
            for start in (0, 1, lanes - 1):
                part = _tuple(f(*[a[start:start + size] for a in ins[:n_in]]))
                assert [p.shape for p in part] == [(size,) + w.shape[1:] for w in whole]
                _assert_same_bits(part, tuple(w[start:start + size] for w in whole), f"{key} {start}+{size}")


def test_results_do_not_depend_on_the_thread_count(ur5_mods):
    """7 * MIN_PER_THREAD + 13 states, so that threads 2, 7 and 0 (one per core) really split the batch
    (with threads=7, 7 threads run at once: counted in /proc/self/task): the bits of threads=1."""
    ins = _states(6, 7 * MIN + 13, SEED + 1)
    for backend, keys in (("extension", CALLS), ("ctypes", ("tau", "rnea_derivatives"))):
        m = ur5_mods[backend]
        for key in keys:
            f, args = getattr(m, key), ins[:CALLS[key]]
            one = f(*args, threads=1)
            for threads in (2, 7, 0):
                _assert_same_bits(f(*args, threads=threads), one, f"{backend} {key} threads={threads}")
    if not os.path.isdir("/proc/self/task"):
        return
    big = _states(6, 7 * 8 * MIN, SEED + 1)     # chunks of ~15 ms each: all 7 threads alive at once
    before, seen = _tasks(), 0
    for _ in range(5):                          # the calling Python thread + 6 batch threads
        t = _background(lambda: ur5_mods["extension"].aba_derivatives(*big, threads=7))
        while t.is_alive():
            seen = max(seen, _tasks() - before)
        t.join()
        if seen >= 7:
            break
    assert seen >= 7, seen


def test_a_non_finite_state_does_not_reach_the_others_and_is_named(ur5_lib, lanes):
    """The C API on NaN/inf inputs (the Python module rejects them): the poisoned states give the
    single-state function's NaN pattern, the others the bits of a clean run; the return code names the
    smallest failing state + 1 whatever the threads, also when it lies in the second thread's chunk."""
    n = 2 * MIN + 24                           # threads=2: chunks [0, ~n/2) and [~n/2, n)
    q, qd, qdd = _states(6, n, SEED + 2)
    shapes = {"M": [(6, 6)], "tau": [(6,)], "rnea_derivatives": [(6, 6)] * 3, "fk": [(4, 4)]}
    n_in = {"M": 1, "tau": 3, "rnea_derivatives": 3, "fk": 1}
    for first, others in ((3 * n // 4, (n - 1,)), (lanes + 2, (3 * n // 4,)), (3 * n // 4 + lanes - 1, ())):
        bad_q, bad_qd = q.copy(), qd.copy()
        bad_q[first, 3] = np.nan
        for k in others:
            bad_qd[k, 0] = np.inf if k % 2 else -np.inf
        bad_q[first - 2, 1] = 1e300            # sin/cos beyond the vector reduction: libm for that lane, finite
        poisoned = {first, *others}
        for key, shape in shapes.items():
            clean_rc, clean = _c_batch(ur5_lib, f"ur5_{key}", [q, qd, qdd][:n_in[key]], shape)
            assert clean_rc == 0
            for threads in (1, 2):
                rc, got = _c_batch(ur5_lib, f"ur5_{key}", [bad_q, bad_qd, qdd][:n_in[key]], shape, threads)
                hit = [first] if n_in[key] == 1 else sorted(poisoned)      # M, fk: only q is poisoned
                assert rc == hit[0] + 1, (key, threads, rc, hit)
                rows = sorted(poisoned | {first - 2})
                single = _c_single(ur5_lib, f"ur5_{key}", [a[rows] for a in [bad_q, bad_qd, qdd][:n_in[key]]],
                                   shape)
                keep = np.setdiff1d(np.arange(n), rows)
                for g, c, s in zip(got, clean, single, strict=True):
                    np.testing.assert_array_equal(g[keep], c[keep], err_msg=f"{key} threads={threads}")
                    for j, k in enumerate(rows):
                        np.testing.assert_array_equal(np.isfinite(g[k]), np.isfinite(s[j]), err_msg=f"{key} {k}")
                        finite = np.isfinite(s[j])
                        assert_batch_close(g[k][finite], s[j][finite], err_msg=f"{key} state {k}")


def test_an_output_that_overflows_from_finite_inputs_is_named(ur5_lib, lanes):
    """Finite inputs, infinite results (qd = 1e200: its square overflows in tau's Coriolis terms and in
    rnea_derivatives): the kernels find the not-finite lanes in their outputs (not only in the inputs),
    whatever the state's position in a block; the return code is the first such state + 1, as the
    single-state function's own return code says."""
    q, qd, qdd = _states(6, 3 * lanes, SEED + 5)
    huge = qd.copy()
    huge[[lanes + 1, 2 * lanes + lanes - 1], 2] = 1e200
    single = getattr(ur5_lib, "ur5_tau")
    single.restype = ctypes.c_int
    single.argtypes = [ctypes.c_void_p] * 4
    out = np.empty(6)
    codes = [single(*[np.ascontiguousarray(a[k]).ctypes.data for a in (q, huge, qdd)], out.ctypes.data)
             for k in range(len(q))]
    assert [k for k, c in enumerate(codes) if c] == [lanes + 1, 3 * lanes - 1]
    for key, shape in (("tau", [(6,)]), ("rnea_derivatives", [(6, 6)] * 3)):
        for start in range(lanes + 2):                     # the first bad state at every lane position
            rc, got = _c_batch(ur5_lib, f"ur5_{key}", [q[start:], huge[start:], qdd[start:]], shape)
            first = lanes + 1 - start
            assert rc == first + 1, (key, start, rc)
            assert not all(np.isfinite(g[first]).all() for g in got)
        rc, _ = _c_batch(ur5_lib, f"ur5_{key}", [q, qd, qdd], shape)
        assert rc == 0


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_the_module_names_the_first_failing_state_in_any_thread(ur5_mods, backend):
    """Finite inputs whose result overflows (qd = 1e200: qd^2 = inf): FloatingPointError naming the
    smallest such state -- in the second of 7 chunks here -- with threads=7 as with threads=1; out= holds
    every state's result, the others bit for bit those of a clean run."""
    m = ur5_mods[backend]
    n = 7 * MIN + 13
    q, qd, qdd = _states(6, n, SEED + 3)
    clean = m.rnea_derivatives(q, qd, qdd, threads=7)
    bad = qd.copy()
    failing = [int(1.3 * n / 7), int(4.5 * n / 7), n - 1]
    bad[failing, 2] = 1e200
    for threads in (1, 7):
        out = tuple(np.empty_like(c) for c in clean)
        with pytest.raises(FloatingPointError) as info:
            m.rnea_derivatives(q, bad, qdd, threads=threads, out=out)
        assert str(info.value) == (f"rnea_derivatives(): the result for state {failing[0]} (the first such) is "
                                   "not finite (NaN or infinity)")
        keep = np.setdiff1d(np.arange(n), failing)
        for o, c in zip(out, clean):
            np.testing.assert_array_equal(o[keep], c[keep])
        assert not np.isfinite(out[0][failing]).all(axis=(1, 2)).any()      # dtau_dq holds qd^2 terms
        later = qd.copy()
        later[failing[1:], 0] = -1e200
        with pytest.raises(FloatingPointError, match=f"tau\\(\\): the result for state {failing[1]} "):
            m.tau(q, later, qdd, threads=threads)
    with pytest.raises(FloatingPointError, match=r"^tau\(\): the result is not finite"):
        m.tau(q[failing[0]], bad[failing[0]], qdd[failing[0]])


def test_float32_batches_are_the_float64_result_rounded_once(ur5_mods):
    """dtype=np.float32: bit for bit the float64 batch of the same (float32) inputs rounded to float32, in
    both backends, for one state and with threads; so within half a float32 ulp (6e-8 relative) of the
    float64 result of those inputs, and close to the float64 result of the unrounded inputs."""
    m, mc = ur5_mods["extension"], ur5_mods["ctypes"]
    ins = _states(6, 2 * MIN + 37, SEED + 4)
    ins32 = [a.astype(np.float32) for a in ins]
    for key, n_in in CALLS.items():
        f, args = getattr(m, key), ins32[:n_in]
        got = _tuple(f(*args, dtype=np.float32))
        assert all(g.dtype == np.float32 for g in got)
        want64 = _tuple(f(*[a.astype(np.float64) for a in args]))
        _assert_same_bits(got, tuple(w.astype(np.float32) for w in want64), key)
        _assert_same_bits(f(*args, dtype="float32", threads=2), got, key)
        _assert_same_bits(getattr(mc, key)(*args, dtype=np.float32, threads=2), got, key)
        assert all(x.dtype == np.float64 for x in _tuple(f(*args)))       # float32 inputs alone: float64
        one = _tuple(f(*[a[5] for a in args], dtype=np.float32))
        _assert_same_bits(one, tuple(g[5] for g in got), key)
        exact = _tuple(f(*ins[:n_in]))
        for g, e in zip(got, exact):
            # the inputs rounded to float32 (|q| <= 2 pi: by up to 2.4e-7 rad) move a result by its
            # derivative times that: observed <= 1.2e-5 of its largest entry (tau; fk 6e-7, M 3e-7)
            scale = np.maximum(1.0, np.abs(e).reshape(len(e), -1).max(axis=1))
            err = np.abs(g - e).reshape(len(e), -1).max(axis=1) / scale
            assert err.max() < 1e-4, (key, err.max())
    assert m.jacobian(ins32[0], frame="body", dtype=np.float32).dtype == np.float32


# ---------------------------------------------------------------------------- the Python options

def _bad_calls(n_states):
    """(function, args, options) calls that must fail, alike in both backends."""
    q = np.zeros((n_states, 6)) if n_states else np.zeros(6)
    lead = (n_states,) if n_states else ()
    readonly = np.empty(lead + (6, 6))
    readonly.setflags(write=False)
    three = np.zeros((3,) + lead + (6, 6))
    inside = three[2].reshape(-1)[:q.size].reshape(q.shape)     # an input in the memory of out[2]
    return [
        ("M", (q,), dict(threads=-1)), ("M", (q,), dict(threads=1.5)), ("M", (q,), dict(threads=True)),
        ("M", (q,), dict(threads="2")), ("M", (q,), dict(threads=None)), ("M", (q,), dict(thread=2)),
        ("M", (q,), dict(dtype=np.int32)), ("M", (q,), dict(dtype="float16")), ("M", (q,), dict(dtype="nonsense")),
        ("M", (q,), dict(dtype=complex)),
        ("M", (q,), dict(out=np.empty(lead + (6, 5)))), ("M", (q,), dict(out=np.empty(lead + (6, 6), np.float32))),
        ("M", (q,), dict(out=np.empty(lead + (6, 6)), dtype=np.float32)),
        ("M", (q,), dict(out=np.empty(lead + (6, 12))[..., ::2])), ("M", (q,), dict(out=readonly)),
        ("M", (q,), dict(out=[[0.0] * 6] * 6)), ("tau", (q, q, q), dict(out=q)),
        ("rnea_derivatives", (q, q, q), dict(out=three[0])), ("rnea_derivatives", (q, q, q), dict(out=tuple(three[:2]))),
        ("rnea_derivatives", (q, q, q), dict(out=(three[0], three[1], three[0]))),
        ("rnea_derivatives", (inside, q, q), dict(out=tuple(three))),
        ("jacobian_body", (q,), dict(threads=-3)),
    ]


def _outcome(call):
    try:
        call()
    except Exception as exc:    # noqa: BLE001 -- the exception itself is compared
        return type(exc), str(exc)
    return None


@pytest.mark.parametrize("n_states", [0, 5])
def test_bad_options_give_the_same_error_in_both_backends(ur5_mods, n_states):
    """threads=, dtype=, out= (and an unknown option): the same exception type and message from the
    extension and from ctypes, for one state (n_states 0) and a batch."""
    expected = [(ValueError, "threads must be >= 0"), (TypeError, "threads must be an int, got float"),
                (TypeError, "threads must be an int, got bool"), (TypeError, "threads must be an int, got str"),
                (TypeError, "threads must be an int, got NoneType"), (TypeError, "unexpected keyword argument 'thread'"),
                (ValueError, "dtype must be float64 or float32, got int32"), (ValueError, "got float16"),
                (TypeError, "dtype must be float64 or float32"), (ValueError, "got complex128"),
                (ValueError, "out must be"), (ValueError, "out must be a writable C-contiguous float64"),
                (ValueError, "out must be a writable C-contiguous float32"), (ValueError, "non-contiguous"),
                (ValueError, "a read-only"), (TypeError, "out must be a NumPy array, got list"),
                (ValueError, "out overlaps input q"), (TypeError, "out must be a tuple of 3 arrays"),
                (TypeError, "out must be a tuple of 3 arrays"), (ValueError, "the arrays of out overlap"),
                (ValueError, "out overlaps input q"), (ValueError, "threads must be >= 0 (0: one per core), got -3")]
    got = {}
    for backend, m in ur5_mods.items():
        got[backend] = [_outcome(lambda m=m, key=key, args=args, kw=kw: getattr(m, key)(*args, **kw))
                        for key, args, kw in _bad_calls(n_states)]
    assert got["extension"] == got["ctypes"]
    for (key, _, kw), outcome, (kind, text) in zip(_bad_calls(n_states), got["ctypes"], expected, strict=True):
        assert outcome is not None and outcome[0] is kind and text in outcome[1], (key, kw, outcome)
        assert outcome[1].startswith(f"{key}(): ") or "keyword" in outcome[1], outcome
    for m in ur5_mods.values():            # what is accepted: numpy ints, huge counts, dtype spellings
        q = np.zeros((n_states, 6)) if n_states else np.zeros(6)
        want = m.M(q)
        for kw in (dict(threads=np.int64(2)), dict(threads=2 ** 40), dict(dtype=float), dict(dtype="float64"),
                   dict(dtype=None, out=None)):
            np.testing.assert_array_equal(m.M(q, **kw), want, err_msg=str(kw))


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_out_is_written_and_returned(ur5_mods, backend):
    m = ur5_mods[backend]
    q, qd, qdd = _states(6, 21, SEED + 5)
    buf = np.full((21, 6), np.nan)
    assert m.tau(q, qd, qdd, out=buf, threads=2) is buf
    np.testing.assert_array_equal(buf, m.tau(q, qd, qdd))
    one = np.full((6, 6), np.nan)
    assert m.jacobian(q[0], frame="body", out=one) is one
    np.testing.assert_array_equal(one, m.jacobian(q[0], frame="body"))
    b32 = np.full((21, 6, 6), np.nan, dtype=np.float32)
    assert m.M(q, dtype=np.float32, out=b32) is b32
    np.testing.assert_array_equal(b32, m.M(q, dtype=np.float32))
    outs = tuple(np.full((21, 6, 6), np.nan) for _ in range(3))
    res = m.aba_derivatives(q, qd, qdd, out=list(outs))
    assert isinstance(res, tuple) and len(res) == 3 and all(r is o for r, o in zip(res, outs))
    _assert_same_bits(res, m.aba_derivatives(q, qd, qdd))
    single = tuple(np.empty((6, 6), dtype=np.float32) for _ in range(3))
    assert all(r is o for r, o in zip(m.rnea_derivatives(q[3], qd[3], qdd[3], dtype=np.float32, out=single), single))
    _assert_same_bits(single, m.rnea_derivatives(q[3], qd[3], qdd[3], dtype=np.float32))


def test_a_large_batch_written_past_the_caches_equals_small_batches(ur5_mods):
    """Results above 8 MB are stored with non-temporal stores: the same bits as small batches (cached
    stores), for an out= whose start is not aligned to the vector width and for 2 threads."""
    m = ur5_mods["extension"]
    q, qd, _ = _states(6, 30011, SEED + 6)              # M: 30011 x 36 doubles = 8.6 MB
    for key, args in (("M", (q,)), ("C", (q, qd))):
        f = getattr(m, key)
        big = f(*args, threads=2)
        assert big.nbytes > 8 << 20
        small = np.concatenate([f(*[a[k:k + 1000] for a in args]) for k in range(0, len(q), 1000)])
        np.testing.assert_array_equal(big, small, err_msg=key)
        flat = np.empty(big.size + 1)
        buf = flat[1:].reshape(big.shape) if flat.ctypes.data % 16 == 0 else flat[:-1].reshape(big.shape)
        assert buf.ctypes.data % 16 == 8                 # the streamed part starts after a head
        np.testing.assert_array_equal(f(*args, out=buf), big, err_msg=key)


def _python_runs_during(call_into, shape, attempts=20):
    """Whether this thread runs Python while a C call runs in another thread -- told by synchronisation,
    not by time: the call fills ``out`` (NaN before the call) state after state, so seeing its first
    state written while its last is still NaN can only happen while the call is running. A call that
    holds the GIL never lets this thread look in between: it sees all NaN before and everything written
    after, on any machine and under any load. Repeated (``attempts``) because the system may not
    schedule this thread at all during one call; the first sighting answers."""
    for _ in range(attempts):
        out = np.full(shape, np.nan)
        entering = threading.Event()

        def run():
            entering.set()
            call_into(out)
        t = threading.Thread(target=run)
        t.start()
        entering.wait()
        seen = False
        while t.is_alive() and not seen:
            seen = not np.isnan(out[0, 0]) and bool(np.isnan(out[-1, -1]))
        t.join()
        assert not np.isnan(out).any()                  # the call did write every state
        if seen:
            return True
    return False


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_python_threads_run_while_a_batch_runs(ur5_out, ur5_mods, backend):
    """The GIL is released during a batch: another Python thread runs while the call is provably still
    writing its output (and the check tells: a ctypes.PyDLL call of the same C function, which holds
    the GIL, fails it)."""
    m = ur5_mods[backend]
    q, qd, tau = _states(6, 100000, SEED + 7)
    assert _python_runs_during(lambda out: m.qdd(q, qd, tau, threads=1, out=out), q.shape)
    held = ctypes.PyDLL(str(ur5_out / "libur5.so")).ur5_qdd_batch
    held.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 4 + [ctypes.c_int]
    ins = [len(q)] + [a.ctypes.data for a in (q, qd, tau)]          # no Python work in the call
    assert not _python_runs_during(lambda out: held(*ins, out.ctypes.data, 1), q.shape, attempts=3)


def test_the_c_batch_api_checks_its_arguments(ur5_lib):
    q, out = np.zeros((2, 6)), np.zeros((2, 6, 6))
    for suffix, dtype in (("_batch", np.float64), ("_batch_f32", np.float32)):
        f = getattr(ur5_lib, "ur5_M" + suffix)
        f.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        f.restype = ctypes.c_long
        q, out = q.astype(dtype), out.astype(dtype)
        assert f(2, q.ctypes.data, out.ctypes.data, 1) == 0
        out[:] = 7
        assert f(2, q.ctypes.data, out.ctypes.data, -1) == -1             # UR5_BAD_ARGUMENT, nothing written
        assert f(-1, q.ctypes.data, out.ctypes.data, 1) == -1
        assert f(2, None, out.ctypes.data, 1) == -1
        assert f(2, q.ctypes.data, None, 0) == -1
        assert (out == 7).all()
        assert f(0, None, None, 0) == 0
        assert f(2, q.ctypes.data, out.ctypes.data, 1000) == 0             # more threads than states: fine


def test_the_libraries_export_only_the_header_api(ur5_out):
    """libur5.so and libur5.a define exactly the functions ur5.h declares: the batch entry points, their
    _f32 variants and ur5_batch_lanes among them; the kernels and their helpers stay static."""
    if shutil.which("nm") is None:
        pytest.skip("no nm")
    api = declared((ur5_out / "ur5.h").read_text(), "ur5")
    assert {"ur5_batch_lanes", "ur5_rnea_derivatives_batch", "ur5_aba_derivatives_batch_f32"} <= api
    assert {f"ur5_{k}_batch{s}" for k in CALLS for s in ("", "_f32")} <= api
    for lib, dynamic in ((ur5_out / "libur5.so", True), (ur5_out / "libur5.a", False)):
        assert defined_globals(lib, dynamic) == api, lib.name
