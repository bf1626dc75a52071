"""The generated ``panda.py`` in a fresh virtual environment that holds only NumPy.

The venv is created with ``python -m venv --without-pip`` (no system site-packages), and
the NumPy already installed here is linked into it (``numpy`` and, when the wheel has one,
``numpy.libs``): offline, quick, and nothing else is importable -- the test checks that
symkin, casadi and sympy are NOT. The module is run in both of its backends (the
CPython extension and ctypes) on random seeded states, single and batched, and compared
here with the in-memory CasADi functions and with Pinocchio on the URDF Panda.

Tolerance 1e-10 absolute: the C is CasADi's own expression graph (agreement to rounding,
~1e-14) and Pinocchio computes the same quantities with other algorithms in doubles
(observed ~1e-13 on M, tau up to ~100 N m). A batch (the vector kernels) equals the single-state
calls to 1e-12 of the largest entry (helpers.assert_batch_close).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import symkin
from helpers import PANDA_CFLAGS, PANDA_FUNCTIONS, assert_batch_close, export_builtin  # noqa: E402
from run_once import once
from symkin.codegen import catalog
from symkin.codegen import export as ex

SEED = 20261213
K = 5
ATOL = 1e-10

SCRIPT = textwrap.dedent("""
    import importlib.util, sys
    import numpy as np
    for name in ("symkin", "casadi", "sympy", "pinocchio"):
        assert importlib.util.find_spec(name) is None, name + " is importable in the NumPy-only venv"
    sys.path.insert(0, sys.argv[1])
    import panda
    data = np.load(sys.argv[2])
    q, qd, qdd = data["q"], data["qd"], data["qdd"]
    out = {"backend": np.array(panda.BACKEND), "n": np.array(panda.n),
           "lower": panda.lower, "upper": panda.upper, "joint_names": np.array(panda.joint_names)}
    calls = {"fk": (q,), "M": (q,), "g": (q,), "C": (q, qd), "tau": (q, qd, qdd), "qdd": (q, qd, qdd)}
    for frame in ("base", "space", "body"):
        out["jacobian_" + frame] = np.stack([panda.jacobian(x, frame=frame) for x in q])
        out["jacobian_" + frame + "_batch"] = panda.jacobian(q, frame=frame)
    for key, args in calls.items():
        f = getattr(panda, key)
        out[key] = np.stack([f(*[a[k] for a in args]) for k in range(len(q))])
        out[key + "_batch"] = f(*args)
    np.savez(sys.argv[3], **out)
""")


def _numpy_only_venv(root: Path) -> Path:
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root)], check=True)
    py = root / "bin" / "python"
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    here = Path(np.__file__).resolve().parent.parent
    for entry in here.iterdir():
        if entry.name == "numpy" or entry.name.startswith(("numpy.libs", "numpy-")):
            (site / entry.name).symlink_to(entry)
    return py


@pytest.fixture(scope="module")
def panda():
    return symkin.load("panda")


def _venv_run(panda, out, tmp):
    """The NumPy-only venv and the module of the export ``out`` in both backends; results written into ``tmp``."""
    py = _numpy_only_venv(tmp / "env")
    rng = np.random.default_rng(SEED)
    lo, hi = np.maximum(panda.lower, -np.pi), np.minimum(panda.upper, np.pi)
    q = rng.uniform(lo, hi, size=(K, panda.n))
    qd = rng.uniform(-2, 2, size=(K, panda.n))
    qdd = rng.uniform(-5, 5, size=(K, panda.n))
    np.savez(tmp / "in.npz", q=q, qd=qd, qdd=qdd)
    (tmp / "run.py").write_text(SCRIPT)
    for backend in ("extension", "ctypes"):
        env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
        if backend == "ctypes":
            env["SYMKIN_BACKEND"] = "ctypes"
        run = subprocess.run([str(py), "-I", str(tmp / "run.py"), str(out), str(tmp / "in.npz"),
                              str(tmp / f"{backend}.npz")], cwd=tmp, env=env, capture_output=True, text=True)
        assert run.returncode == 0, run.stderr[-3000:]


@pytest.fixture(scope="module")
def results(panda, tmp_path_factory):
    """Made once per test run, whatever the number of pytest-xdist workers (``run_once.once``), from the
    panda export tests/test_codegen_ships.py reads too (the default functions and ik, -O2 -Werror)."""
    if ex.find_compiler() is None or shutil.which("make") is None:
        pytest.skip("no C compiler / make")
    out, _ = export_builtin(tmp_path_factory, "panda", PANDA_FUNCTIONS, PANDA_CFLAGS)
    tmp = once(tmp_path_factory, "codegen-venv-panda", lambda folder: _venv_run(panda, out, folder))
    states = np.load(tmp / "in.npz")
    got = {backend: dict(np.load(tmp / f"{backend}.npz")) for backend in ("extension", "ctypes")}
    return dict(q=states["q"], qd=states["qd"], qdd=states["qdd"], got=got)


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_module_reports_its_robot(panda, results, backend):
    r = results["got"][backend]
    assert str(r["backend"]) == backend
    assert int(r["n"]) == 7 and list(r["joint_names"]) == panda.joint_names
    np.testing.assert_array_equal(r["lower"], panda.lower)
    np.testing.assert_array_equal(r["upper"], panda.upper)


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_numpy_only_module_matches_casadi_single_and_batched(panda, results, backend):
    r = results["got"][backend]
    q, qd, qdd = results["q"], results["qd"], results["qdd"]
    for e in catalog.collect(panda, catalog.DEFAULT_FUNCTIONS):
        args = [q, qd, qdd][:e.n_in]      # qdd(q, qd, tau): qdd's third input is a torque
        assert r[e.key].shape == (K,) + e.out_shape
        for k in range(K):
            assert_batch_close(r[e.key + "_batch"][k], r[e.key][k], err_msg=e.key)
            want = np.array(e.function(*[a[k] for a in args])).reshape(e.out_shape)
            np.testing.assert_allclose(r[e.key][k], want, atol=ATOL, rtol=0, err_msg=e.key)


def _pinocchio_panda(panda):
    pin = pytest.importorskip("pinocchio")
    sys.path.insert(0, str(Path(__file__).parent))
    from robot_data import urdf
    from test_builtin_robots import _chain_only_urdf
    model = pin.buildModelFromXML(_chain_only_urdf(urdf("panda_description/urdf/panda.urdf"), "panda_link8"))
    model.armature = np.array([float(j.motor_inertia * j.gear_ratio ** 2) for j in panda.joints])
    return pin, model, model.createData(), model.getFrameId("panda_link8")


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_numpy_only_module_matches_pinocchio(panda, results, backend):
    pin, model, data, fid = _pinocchio_panda(panda)
    r = results["got"][backend]
    viscous = np.array([float(j.viscous) for j in panda.joints])
    coulomb = np.array([float(j.coulomb) for j in panda.joints])
    frames = {"base": pin.LOCAL_WORLD_ALIGNED, "space": pin.WORLD, "body": pin.LOCAL}
    for k in range(K):
        q, qd, x = results["q"][k], results["qd"][k], results["qdd"][k]
        friction = viscous * qd + coulomb * np.sign(qd)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(r["fk"][k], data.oMf[fid].homogeneous, atol=ATOL, rtol=0)
        for frame, rf in frames.items():
            J = pin.computeFrameJacobian(model, data, q, fid, rf)
            np.testing.assert_allclose(r[f"jacobian_{frame}"][k], J, atol=ATOL, rtol=0, err_msg=frame)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(r["M"][k], M, atol=ATOL, rtol=0)
        np.testing.assert_allclose(r["C"][k], pin.computeCoriolisMatrix(model, data, q, qd), atol=ATOL, rtol=0)
        np.testing.assert_allclose(r["g"][k], pin.computeGeneralizedGravity(model, data, q), atol=ATOL, rtol=0)
        np.testing.assert_allclose(r["tau"][k], pin.rnea(model, data, q, qd, x) + friction, atol=ATOL, rtol=0)
        np.testing.assert_allclose(r["qdd"][k], pin.aba(model, data, q, qd, x - friction), atol=ATOL, rtol=0)
