"""The generated Python module checks its inputs the same way in both backends.

One export (a 2-joint spec with two free parameters p, so every kind of input occurs) is built
once; the module is imported three ways: with its CPython extension, with ``SYMKIN_BACKEND=ctypes``,
and from a copy of the folder without the extension (ctypes because there is nothing else). Every
call below -- good ones, and bad ones of each kind (arguments, dtype, shape, finiteness) -- must give
the same result in all three: equal arrays, or the same exception type with the same message.
The good calls are also checked against the in-memory CasADi functions (1e-12: same expression graph).
"""
from __future__ import annotations

import inspect
import shutil

import numpy as np
import pytest

import symkin
from helpers import import_generated  # noqa: E402
from symkin.codegen import export as ex

PAYLOAD = ("name: payload\nconvention: dh\nparameters: {m: null, l: null}\ngravity: [0, -9.81, 0]\njoints:\n"
           "  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0,"
           " link: {mass: 2, com: [-0.5, 0, 0], inertia: [0, 0.1, 0.1, 0, 0, 0]}}\n"
           "  - {name: q2, type: revolute, a: l, alpha: 0, d: 0, theta: 0,"
           " link: {mass: m, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}}\n")
KEYS = ("fk", "jacobian_base", "jacobian_space", "jacobian_body", "M", "C", "g", "tau", "qdd")


def _import(folder, backend=None):
    return import_generated(folder, "payload", backend)


@pytest.fixture(scope="module")
def modules(tmp_path_factory):
    if ex.find_compiler() is None or shutil.which("make") is None:
        pytest.skip("no C compiler / make")
    root = tmp_path_factory.mktemp("inputs")
    (root / "payload.yaml").write_text(PAYLOAD)
    robot = symkin.load(str(root / "payload.yaml"))
    out = root / "out"
    ex.export(robot, out, cflags="-O1 -Wall -Wextra -Werror")
    bare = root / "bare"
    bare.mkdir()
    for p in out.iterdir():
        if not p.name.startswith("_payload_ext") or p.suffix != ".so":
            shutil.copy(p, bare / p.name)
    mods = {"extension": _import(out), "ctypes": _import(out, "ctypes"), "no extension": _import(bare)}
    assert [m.BACKEND for m in mods.values()] == ["extension", "ctypes", "ctypes"]
    return robot, mods


q, qd, qdd = np.array([0.3, -0.7]), np.array([1.0, 0.5]), np.array([-0.2, 0.4])
p = np.array([1.5, 0.6])
Q = np.random.default_rng(5).uniform(-2, 2, (4, 2))
nan_at_3_1 = Q.copy()
nan_at_3_1[3, 1] = np.inf

GOOD = {
    "positional": lambda m: m.tau(q, qd, qdd, p),
    "keywords": lambda m: m.tau(q=q, qd=qd, qdd=qdd, p=p),
    "keywords, any order": lambda m: m.tau(p=p, qdd=qdd, q=q, qd=qd),
    "mixed": lambda m: m.C(q, qd=qd, p=p),
    "lists": lambda m: m.M([0.3, -0.7], [1.5, 0.6]),
    "ints": lambda m: m.fk(np.array([0, 1]), np.array([1, 2])),
    "float32": lambda m: m.g(q.astype(np.float32), p),
    "strided": lambda m: m.fk(np.ones((2, 2))[:, 0], p),
    "batch": lambda m: m.qdd(Q, Q, Q, p),
    "empty batch": lambda m: m.fk(np.zeros((0, 2)), p),
    "jacobian by name": lambda m: m.jacobian(q=q, p=p, frame="body"),
}
BAD = {
    "complex": lambda m: m.fk(q + 0j, p),
    "complex p": lambda m: m.M(q, p + 1j),
    "bool": lambda m: m.fk(np.array([True, False]), p),
    "None": lambda m: m.fk(None, p),
    "strings": lambda m: m.fk(["0", "1"], p),
    "objects": lambda m: m.fk(np.array([0.1, 0.2], dtype=object), p),
    "ragged": lambda m: m.fk([[0, 0], [1]], p),
    "nan": lambda m: m.fk(np.array([0.0, np.nan]), p),
    "inf in a batch": lambda m: m.M(nan_at_3_1, p),
    "-inf in p": lambda m: m.g(q, [1.0, -np.inf]),
    "p too long": lambda m: m.M(q, [1.0, 2.0, 3.0]),
    "p per state": lambda m: m.M(Q, np.ones((4, 2))),
    "q too short": lambda m: m.M(np.zeros(3), p),
    "3-D q": lambda m: m.fk(np.zeros((2, 2, 2)), p),
    "scalar q": lambda m: m.fk(0.5, p),
    "batches differ": lambda m: m.C(Q, Q[:3], p),
    "single and batch": lambda m: m.C(q, Q, p),
    "missing": lambda m: m.tau(q, qd, p=p),
    "missing p": lambda m: m.M(q=q),
    "too many": lambda m: m.M(q, p, q),
    "too many with keywords": lambda m: m.fk(q, p, q, x=1),
    "unexpected keyword": lambda m: m.M(q, p, frame="body"),
    "twice": lambda m: m.M(q, p, q=q),
    "bad frame": lambda m: m.jacobian(q, p, frame="world"),
}


def _outcome(call, m):
    try:
        return ("ok", np.asarray(call(m)))
    except Exception as exc:                      # noqa: BLE001 - the outcome is what is compared
        return (type(exc), str(exc))


@pytest.mark.parametrize("case", list(GOOD))
def test_good_calls_give_the_same_numbers_in_every_backend(modules, case):
    robot, mods = modules
    results = {b: _outcome(GOOD[case], m) for b, m in mods.items()}
    kinds = {b: r[0] for b, r in results.items()}
    assert set(kinds.values()) == {"ok"}, results
    first = results["extension"][1]
    for b, (_, value) in results.items():
        np.testing.assert_array_equal(value, first, err_msg=b)


def test_good_calls_are_the_casadi_functions(modules):
    robot, mods = modules
    fixed = robot.with_parameters({"m": p[0], "l": p[1]})
    want = np.array(fixed.function("tau")(q, qd, qdd)).ravel()
    for m in mods.values():
        np.testing.assert_allclose(m.tau(q=q, qd=qd, qdd=qdd, p=p), want, atol=1e-12)
        np.testing.assert_allclose(m.jacobian(q=q, p=p, frame="body"),
                                   np.array(fixed.function("jacobian", frame="body")(q)), atol=1e-12)


@pytest.mark.parametrize("case", list(BAD))
def test_bad_calls_fail_with_the_same_error_in_every_backend(modules, case):
    robot, mods = modules
    results = {b: _outcome(BAD[case], m) for b, m in mods.items()}
    ext = results["extension"]
    assert ext[0] in (TypeError, ValueError), results
    for b, r in results.items():
        assert r == ext, f"{b}: {r} != extension: {ext}"


def test_the_messages_say_what_is_wrong(modules):
    _, mods = modules
    m = mods["ctypes"]
    expect = {
        "complex": (TypeError, "fk(): q must hold real numbers (int or float), got dtype complex128"),
        "nan": (ValueError, "fk(): q must be finite; q[1] is nan"),
        "inf in a batch": (ValueError, "M(): q must be finite; q[3, 1] is inf"),
        "-inf in p": (ValueError, "g(): p must be finite; p[1] is -inf"),
        "p per state": (ValueError, "M(): p must have shape (2,) (one vector for every state), got (4, 2)"),
        "q too short": (ValueError, "M(): q must have shape (2,) or (N, 2), got (3,)"),
        "missing": (TypeError, "tau() missing argument 'qdd'"),
        "too many": (TypeError, "M() takes 2 arguments (3 given)"),
        "unexpected keyword": (TypeError, "M() got an unexpected keyword argument 'frame'"),
        "twice": (TypeError, "M() got multiple values for argument 'q'"),
    }
    for case, want in expect.items():
        assert _outcome(BAD[case], m) == want, case


def test_signatures_and_docstrings_are_identical(modules):
    _, mods = modules
    ext = mods["extension"]
    for key in KEYS + ("jacobian",):
        sig = inspect.signature(getattr(ext, key))
        assert list(sig.parameters)[0] == "q" and "p" in sig.parameters
        for b, m in mods.items():
            f = getattr(m, key)
            assert inspect.signature(f) == sig, (b, key)
            assert f.__doc__ == getattr(ext, key).__doc__, (b, key)
            assert f.__name__ == getattr(ext, key).__name__
    assert str(inspect.signature(ext.tau)) == "(q, qd, qdd, p, *, threads=1, dtype=None, out=None)"
    assert str(inspect.signature(ext.jacobian)) == "(q, p, frame='base', *, threads=1, dtype=None, out=None)"
