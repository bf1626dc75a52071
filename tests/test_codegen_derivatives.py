"""Exported derivative functions (several outputs), jacobian_dot, and the operation counts of every export.

The UR5 is exported once (C, Python, casadi; -O1 to keep the build short) with ``rnea_derivatives``,
``aba_derivatives`` (three outputs each), ``Minv``, ``dtau_dq`` and ``jacobian_dot``. The C library
(through ctypes, single and batched), the Python module (extension and ctypes backends) and the
``.casadi`` files must give CasADi's in-memory values to 1e-12 relative to max(1, |value|): they evaluate the
same expressions in the same order (observed: identical bits). A batched call (the vector kernels of
NAME_batch.c) equals the single-state call to 1e-12 of the largest entry (helpers.assert_batch_close).
"""
from __future__ import annotations

import ctypes
import shutil

import casadi as ca
import numpy as np
import pytest

import symkin
from helpers import UR5_CFLAGS, UR5_WITH_DERIVATIVES, assert_batch_close, export_ur5  # noqa: E402
from symkin.cli import main
from symkin.codegen import catalog
from symkin.codegen import export as ex
from symkin.codegen.operations import count_operations
from test_codegen import _import

SEED = 77
FUNCTIONS = ["fk", "tau", "rnea_derivatives", "aba_derivatives", "Minv", "dtau_dq", "jacobian_dot"]
HAVE_CC = ex.find_compiler() is not None and shutil.which("make") is not None


def rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.fixture(scope="module")
def ur5():
    return symkin.load("ur5")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return export_ur5(tmp_path_factory, UR5_WITH_DERIVATIVES, cflags=UR5_CFLAGS)     # shared with test_codegen_batch


def _reference(ur5, key, args):
    e = {x.key: x for x in catalog.collect(ur5, FUNCTIONS)}[key]
    out = e.function(*args)
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.asarray(o, dtype=float).reshape(spec.shape) for o, spec in zip(out, e.outputs)]


def test_catalog_describes_every_output(ur5):
    e = {x.key: x for x in catalog.collect(ur5, FUNCTIONS)}
    assert [o.name for o in e["rnea_derivatives"].outputs] == ["dtau_dq", "dtau_dqd", "M"]
    assert [o.name for o in e["aba_derivatives"].outputs] == ["dqdd_dq", "dqdd_dqd", "Minv"]
    assert all(o.shape == (6, 6) for o in e["aba_derivatives"].outputs)
    assert {"jacobian_dot_base", "jacobian_dot_space", "jacobian_dot_body"} <= set(e)
    assert e["tau"].n_out == 1 and e["tau"].out_shape == (6,)


def test_c_library_gives_the_casadi_values_single_and_batched(ur5, built):
    out, _ = built
    lib = ctypes.CDLL(str(out / "libur5.so"))
    rng = np.random.default_rng(SEED)
    K = 4
    ins = [np.ascontiguousarray(rng.uniform(-1.5, 1.5, (K, 6))) for _ in range(3)]
    for e in catalog.collect(ur5, FUNCTIONS):
        single, batch = getattr(lib, f"ur5_{e.key}"), getattr(lib, f"ur5_{e.key}_batch")
        outs_b = [np.zeros((K,) + o.shape) for o in e.outputs]
        assert batch(ctypes.c_long(K), *[a.ctypes.data_as(ctypes.c_void_p) for a in ins[:e.n_in]],
                     *[o.ctypes.data_as(ctypes.c_void_p) for o in outs_b], ctypes.c_int(1)) == 0
        for k in range(K):
            args = [np.ascontiguousarray(a[k]) for a in ins[:e.n_in]]
            outs = [np.zeros(o.shape) for o in e.outputs]
            assert single(*[a.ctypes.data_as(ctypes.c_void_p) for a in args],
                          *[o.ctypes.data_as(ctypes.c_void_p) for o in outs]) == 0
            for got, got_b, want in zip(outs, outs_b, _reference(ur5, e.key, args)):
                assert rel(got, want) < 1e-12, e.key
                assert_batch_close(got_b[k], got, err_msg=e.key)


@pytest.mark.parametrize("backend", [None, "ctypes"])
def test_python_module_returns_a_tuple_of_the_casadi_values(ur5, built, backend):
    out, _ = built
    mod = _import(out, "ur5", backend)
    assert mod.BACKEND == (backend or "extension")
    rng = np.random.default_rng(SEED)
    q, qd, x = (rng.uniform(-1.5, 1.5, 6) for _ in range(3))
    for key, args in [("rnea_derivatives", (q, qd, x)), ("aba_derivatives", (q, qd, x)), ("Minv", (q,)),
                      ("dtau_dq", (q, qd, x))]:
        got = getattr(mod, key)(*args)
        got = got if isinstance(got, tuple) else (got,)
        for g, want in zip(got, _reference(ur5, key, args)):
            assert g.shape == want.shape and rel(g, want) < 1e-12
    Q = rng.uniform(-1.5, 1.5, (5, 6))
    dq, dv, M = mod.rnea_derivatives(Q, Q, Q)
    assert dq.shape == dv.shape == M.shape == (5, 6, 6)
    assert rel(M[3], ur5.function("M")(Q[3])) < 1e-12
    for frame in ("base", "space", "body"):
        assert rel(mod.jacobian_dot(q, qd, frame=frame), ur5.function("jacobian_dot", frame=frame)(q, qd)) < 1e-12
    assert mod.jacobian_dot(Q, Q).shape == (5, 6, 6)
    with pytest.raises(ValueError):
        mod.jacobian_dot(q, qd, frame="tool")
    assert "(dtau_dq, dtau_dqd, M)" in mod.rnea_derivatives.__doc__


def test_casadi_files_keep_every_output(ur5, built):
    out, _ = built
    f = ca.Function.load(str(out / "ur5_aba_derivatives.casadi"))
    assert f.n_out() == 3 and f.name_out() == ["dqdd_dq", "dqdd_dqd", "Minv"]
    rng = np.random.default_rng(SEED)
    args = [rng.uniform(-1, 1, 6) for _ in range(3)]
    for got, want in zip(f(*args), ur5.function("aba_derivatives")(*args)):
        assert rel(got, want) == 0.0


def test_header_declares_every_output_and_its_cost(ur5, built):
    out, res = built
    h = (out / "ur5.h").read_text()
    assert ("int ur5_rnea_derivatives(const double *q, const double *qd, const double *qdd, double *dtau_dq, "
            "double *dtau_dqd, double *M);") in h
    assert "long ur5_aba_derivatives_batch(long n_states, const double *q, const double *qd, const double *tau, " \
           "double *dqdd_dq, double *dqdd_dqd, double *Minv, int threads);" in h
    costs = [line for line in h.splitlines() if "cost:" in line]
    assert len(costs) == len(catalog.collect(ur5, UR5_WITH_DERIVATIVES))
    assert all("mul" in c and "add" in c and "transcendental" in c and "SX instructions" in c for c in costs)
    keys = [k for k, _ in res.operations]
    assert keys == [e.key for e in catalog.collect(ur5, UR5_WITH_DERIVATIVES)] and "rnea_derivatives" in keys


def test_operation_counts_come_from_the_sx_graph():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [ca.sin(x) * y + ca.cos(y) / x - x * x, ca.sqrt(y) + ca.fabs(x)])
    c = count_operations(f)
    assert (c.multiplications, c.divisions, c.additions, c.transcendental) == (2, 1, 3, 3)
    assert c.by_function == {"sin": 1, "cos": 1, "sqrt": 1} and c.other == 1
    assert "2 mul, 1 div, 3 add, 3 transcendental (cos 1, sin 1, sqrt 1), 1 other" in c.text()
    assert c.instructions == f.n_instructions()


def test_export_prints_the_operation_counts(tmp_path, capsys):
    assert main(["export", "planar2r", "--out", str(tmp_path / "p"), "--no-build", "--target", "casadi",
                 "--functions", "tau,rnea_derivatives,aba_derivatives,Minv"]) == 0
    captured = capsys.readouterr()
    out = captured.out.splitlines()
    assert captured.err.startswith("planar2r: wrote")            # what was written: stderr; the counts: stdout
    rows = {line.split()[0]: line for line in out}
    assert set(rows) == {"tau", "rnea_derivatives", "aba_derivatives", "Minv"}
    f = symkin.load("planar2r").function("rnea_derivatives")
    assert f"{count_operations(f).multiplications} mul" in rows["rnea_derivatives"]
    assert (tmp_path / "p" / "planar2r_rnea_derivatives.casadi").is_file()
