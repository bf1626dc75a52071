"""The joint angles' sin/cos of the generated C, computed in one vectorised pass (symkin.codegen.trig):
the rewritten C against NumPy's sin/cos (independent of CasADi and of libmvec), with glibc's vector
functions (four lanes where the CPU has AVX2, two) and with the scalar fallback (``-DSYMKIN_NO_LIBMVEC``)."""
import ctypes
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

from symkin.codegen.c import CODEGEN_OPTIONS
from symkin.codegen.trig import hoist_trig

CC = shutil.which("cc") or shutil.which("gcc")


def _expressions(q, p):
    """Angles' sin/cos and a parameter's cos (hoisted), a sine of a sum (left to libm), sin^2 + cos^2."""
    n = q.shape[0]
    out = [ca.sin(q[i]) * ca.cos(q[(i + 1) % n]) + ca.cos(q[i]) for i in range(n)]
    out += [ca.sin(q[0] + q[1]), ca.cos(p[0]) * ca.sin(q[n - 1]), ca.sin(q[2]) ** 2 + ca.cos(q[2]) ** 2]
    return ca.vertcat(*out)


def _reference(q, p):
    n = len(q)
    out = [np.sin(q[i]) * np.cos(q[(i + 1) % n]) + np.cos(q[i]) for i in range(n)]
    out += [np.sin(q[0] + q[1]), np.cos(p[0]) * np.sin(q[n - 1]), np.sin(q[2]) ** 2 + np.cos(q[2]) ** 2]
    return np.array(out)


N = 7   # one full AVX2 group, a partial one (and three SSE2 pairs and a half)


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    q, p = ca.SX.sym("q", N), ca.SX.sym("p", 1)
    f = ca.Function("trig_f", [q, p], [_expressions(q, p)])
    cg = ca.CodeGenerator("trig.c", dict(CODEGEN_OPTIONS, with_export=True, prefix="trig"))
    cg.add(f)
    text, n = hoist_trig(cg.dump())
    return tmp_path_factory.mktemp("trig"), text, n, f.sz_w()


def test_only_the_angles_sin_and_cos_are_hoisted(sources):
    _, text, n, _ = sources
    assert n == N + 1   # the 7 angles and the parameter, an input entry too
    body = text[text.index("symkin_sincos(8, symkin_x"):]
    # what is left to libm: the sine of a sum of angles
    assert body.count("=sin(") == 1 and body.count("=cos(") == 0
    assert "symkin_sin[6]" in body and "symkin_cos[7]" in body


@pytest.mark.skipif(CC is None, reason="no C compiler")
@pytest.mark.parametrize("flags", [[], ["-DSYMKIN_SINCOS_NO_AVX2"], ["-DSYMKIN_NO_LIBMVEC"]],
                         ids=["libmvec", "libmvec-sse2", "libm"])
def test_the_rewritten_c_agrees_with_numpy(sources, flags):
    tmp, text, _, sz_w = sources
    src = tmp / "trig.c"
    src.write_text(text)
    lib = tmp / f"libtrig{abs(hash(tuple(flags)))}.so"
    subprocess.run([CC, "-O2", "-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter", "-fPIC", "-shared", *flags, str(src), "-o", str(lib),
                    "-lm"], check=True, capture_output=True)
    dll = ctypes.CDLL(str(lib))
    dll.trig_f.restype = ctypes.c_int
    rng = np.random.default_rng(5)
    dbl = ctypes.POINTER(ctypes.c_double)
    worst = 0.0
    for scale in (1.0, 4.0, 100.0):
        for _ in range(200):
            q = rng.uniform(-scale, scale, N)
            p = rng.uniform(-3, 3, 1)
            out = np.zeros(N + 3)
            args = (dbl * 2)(q.ctypes.data_as(dbl), p.ctypes.data_as(dbl))
            res = (dbl * 1)(out.ctypes.data_as(dbl))
            w = np.zeros(max(int(sz_w), 1))
            assert dll.trig_f(args, res, None, w.ctypes.data_as(dbl), 0) == 0
            ref = _reference(q, p)
            worst = max(worst, float(np.max(np.abs(out - ref) / np.maximum(np.abs(ref), 1.0))))
    # libmvec is within 4 ulp of the correctly rounded sin/cos (glibc's manual; 2 ulp measured); each entry
    # is at most three such roundings deep
    assert worst < 4e-15
