"""The PyTorch target (``symkin export --target torch``, ``robot.torch(name)``).

As tests/test_codegen_jax.py: every exported function of the Panda, the UR5, the allegro hand and a
floating-base robot (HOPPER: nq = 9, nv = 8) equals CasADi's in-memory evaluation to 1e-12 relative to max(1, |value|) in float64, for batch
shapes (), (1,), (7,), (3, 5); ``torch.func.vmap`` and ``torch.compile`` give the same values; the
autograd Jacobians of ``qdd`` equal symkin's analytic ``aba_derivatives`` (CasADi's symbolic
derivatives), those of ``tau`` ``rnea_derivatives``, to 1e-9 (on the floating base along
``integrate(q, delta)``: the tangent-space derivatives). PyTorch is not a test dependency
(``pip install -e '.[test]'`` would pull a multi-GB CUDA build on a fresh machine): these tests skip,
with the reason shown, when it is not installed (``pip install 'symkin[torch]'`` runs them).
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from helpers import LEARNING_ROBOTS, import_generated, learning_export, learning_inputs, reference_values, run

#: PyTorch, imported by the first test of this file that runs (not at collection)
torch = None


@pytest.fixture(scope="module", autouse=True)
def _torch():
    global torch
    torch = pytest.importorskip("torch", reason="PyTorch is not installed (pip install 'symkin[torch]'; not part "
                                                "of the test extra)")

SEED = 2028
BATCHES = [(), (1,), (7,), (3, 5)]
RTOL = 1e-12
F32 = {"fk": 2e-6, "M": 2e-6, "tau": 5e-6, "qdd": 5e-4}


def rel(a, b):
    a = a.detach().numpy() if isinstance(a, torch.Tensor) else np.asarray(a, dtype=float)
    b = b.detach().numpy() if isinstance(b, torch.Tensor) else np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.fixture(scope="module", params=LEARNING_ROBOTS)
def exported(request, tmp_path_factory):
    robot, folder, functions = learning_export(tmp_path_factory, request.param)
    return robot, import_generated(folder, f"{robot.name}_torch"), functions


def _panda(tmp_path_factory):
    robot, folder, functions = learning_export(tmp_path_factory, "panda")
    return robot, import_generated(folder, f"{robot.name}_torch"), functions


def _outputs(y):
    return list(y) if isinstance(y, tuple) else [y]


def test_every_function_equals_casadi_for_every_batch_shape(exported):
    robot, module, functions = exported
    assert module.n == robot.n and module.BACKEND == "torch" and set(module.FUNCTIONS) == set(functions)
    for k, (key, e) in enumerate(functions.items()):
        for batch in BATCHES:
            args = [torch.from_numpy(a) for a in learning_inputs(robot, e, batch, SEED + k)]
            got = _outputs(getattr(module, key)(*args))
            for y, o in zip(got, e.outputs):
                assert tuple(y.shape) == tuple(batch) + tuple(o.shape) and y.dtype == torch.float64, (key, batch)
            for idx in np.ndindex(*batch):
                want = reference_values(e, [a[idx].numpy() for a in args])
                for y, w, o in zip(got, want, e.outputs):
                    assert rel(y[idx], w) < RTOL, (robot.name, key, o.name, batch, idx, rel(y[idx], w))


def test_autograd_of_qdd_and_tau_equal_the_analytic_derivatives(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    q, qd, qdd = [torch.from_numpy(a) for a in learning_inputs(robot, functions["tau"], (), SEED)]
    tau = module.tau(q, qd, qdd).detach()
    jac = torch.autograd.functional.jacobian(module.qdd, (q, qd, tau))
    want = reference_values(functions["aba_derivatives"], [q.numpy(), qd.numpy(), tau.numpy()])
    for got, w in zip(jac, want):
        assert rel(got, w) < 1e-9
    jac = torch.func.jacrev(module.tau, argnums=(0, 1, 2))(q, qd, qdd)
    want = reference_values(functions["rnea_derivatives"], [q.numpy(), qd.numpy(), qdd.numpy()])
    for got, w in zip(jac, want):
        assert rel(got, w) < 1e-9
    # backward through a batch: a loss of qdd, its gradient in tau is Minv^T dL/dqdd per state
    Q, QD, TAU = [torch.from_numpy(a) for a in learning_inputs(robot, functions["qdd"], (4,), SEED + 1)]
    TAU.requires_grad_(True)
    module.qdd(Q, QD, TAU).sum().backward()
    for i in range(4):
        Minv = reference_values(functions["Minv"], [Q[i].numpy()])[0]
        assert rel(TAU.grad[i], Minv.T @ np.ones(7)) < 1e-9


def test_floating_base_gradients_are_the_tangent_space_derivatives(tmp_path_factory):
    """A free-flyer (nq = 9, nv = 8): the autograd Jacobians of tau and qdd along integrate(q, delta) at
    delta = 0 equal rnea_derivatives / aba_derivatives (tangent space; finite: the norm of delta = 0 in
    the exp map is a sqrt whose derivative at 0 the module takes as 0); in the nq coordinates nv x nq."""
    robot, folder, functions = learning_export(tmp_path_factory, "hopper")
    module = import_generated(folder, "hopper_torch")
    assert (module.n, module.nq, module.nv) == (8, 9, 8)
    q, qd, qdd = [torch.from_numpy(a) for a in learning_inputs(robot, functions["tau"], (), SEED + 20)]
    zero = torch.zeros(robot.nv, dtype=torch.float64)
    want = reference_values(functions["rnea_derivatives"], [q.numpy(), qd.numpy(), qdd.numpy()])
    dq = torch.func.jacrev(lambda d: module.tau(module.integrate(q, d), qd, qdd))(zero)
    assert rel(dq, want[0]) < 1e-9 and rel(torch.func.jacrev(module.tau, argnums=1)(q, qd, qdd), want[1]) < 1e-9
    assert tuple(torch.func.jacrev(module.tau)(q, qd, qdd).shape) == (8, 9)        # in the nq coordinates
    tau = module.tau(q, qd, qdd).detach()
    want = reference_values(functions["aba_derivatives"], [q.numpy(), qd.numpy(), tau.numpy()])
    dq = torch.autograd.functional.jacobian(lambda d: module.qdd(module.integrate(q, d), qd, tau), zero)
    dqd, dtau = torch.autograd.functional.jacobian(lambda v, t: module.qdd(q, v, t), (qd, tau))
    assert rel(dq, want[0]) < 1e-9 and rel(dqd, want[1]) < 1e-9 and rel(dtau, want[2]) < 1e-9


def test_vmap_and_compile_give_the_same_values(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    q, qd, qdd = [torch.from_numpy(a) for a in learning_inputs(robot, functions["tau"], (3, 5), SEED)]
    eager = module.tau(q, qd, qdd)
    assert rel(torch.func.vmap(torch.func.vmap(module.tau))(q, qd, qdd), eager) < RTOL
    assert rel(torch.func.vmap(module.tau, in_dims=(0, None, 0))(q[0], qd[0, 0], qdd[0]),
               module.tau(q[0], qd[0, 0], qdd[0])) < RTOL
    # the whole function is one graph (fullgraph: no graph break), through TorchDynamo and AOTAutograd
    compiled = torch.compile(module.g, fullgraph=True, backend="aot_eager")
    assert rel(compiled(q), module.g(q)) < RTOL


def test_torch_compile_with_inductor_on_a_small_function():
    """The default backend (Inductor: generated C++) on the smallest function: compiling takes seconds.
    Without Inductor's precompiled header (which pays off from the second kernel a process compiles):
    the cold compile of this one kernel took 17.7 s with it, 12.7 s without."""
    import torch._inductor.config as inductor
    import symkin
    robot = symkin.load("planar2r")
    g = robot.torch("g")
    q = torch.tensor([[0.3, -0.2], [1.0, 2.0]], dtype=torch.float64)
    compiled = torch.compile(g, fullgraph=True)
    with inductor.patch(cpp_cache_precompile_headers=False):
        assert rel(compiled(q), g(q)) < RTOL
    assert rel(g(q)[1], robot.numeric("g")(q[1].numpy())) < RTOL


def test_float32_and_the_device_of_the_inputs(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    for key, bound in F32.items():
        e = functions[key]
        args = learning_inputs(robot, e, (50,), SEED + 3)
        if key == "qdd":
            args[2] = module.tau(*[torch.from_numpy(a) for a in args[:2]],
                                 torch.from_numpy(learning_inputs(robot, e, (50,), SEED + 4)[2] / 5)).numpy()
        y32 = getattr(module, key)(*[torch.from_numpy(a.astype(np.float32)) for a in args])
        assert y32.dtype == torch.float32
        y64 = getattr(module, key)(*[torch.from_numpy(a.astype(np.float32).astype(np.float64)) for a in args])
        y32, y64 = y32.numpy().astype(float), y64.numpy()
        axes = tuple(range(1, y64.ndim))
        err = np.abs(y32 - y64).max(axis=axes) / np.abs(y64).max(axis=axes)
        assert err.max() < bound, (key, err.max())
    q = torch.zeros(7, dtype=torch.float64, device="cpu")
    assert module.M(q).device == q.device
    # float32 and float64 together: the promoted type
    assert module.tau(q.float(), q, q).dtype == torch.float64


def test_bad_inputs_name_the_argument_and_the_shape(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    q = torch.zeros(7, dtype=torch.float64)
    with pytest.raises(ValueError, match=r"tau\(\): qd must have shape \(\.\.\., 7\), got \(6,\)"):
        module.tau(q, torch.zeros(6, dtype=torch.float64), q)
    with pytest.raises(TypeError, match=r"M\(\): q must be a float32 or float64 tensor of shape \(\.\.\., 7\), "
                                         r"got dtype torch.int64"):
        module.M(torch.zeros(7, dtype=torch.int64))
    with pytest.raises(TypeError, match=r"M\(\): q must be a float32 or float64 array of shape \(\.\.\., 7\), "
                                         r"got dtype int32"):
        module.M(np.zeros(7, dtype=np.int32))
    with pytest.raises(ValueError, match=r"tau\(\): qd has shape \(5, 7\): its leading dimensions \(5,\) do not "
                                         r"broadcast with those of q \(\(3,\)\); expected shape \(\.\.\., 7\)"):
        module.tau(torch.zeros(3, 7, dtype=torch.float64), torch.zeros(5, 7, dtype=torch.float64),
                   torch.zeros(3, 7, dtype=torch.float64))
    # NumPy arrays and lists are converted (lists to the default dtype)
    assert module.M(np.zeros(7)).dtype == torch.float64
    assert module.M([0.0] * 7).dtype == torch.get_default_dtype()


def test_robot_torch_in_process_equals_the_module(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    q, qd, tau = [torch.from_numpy(a) for a in learning_inputs(robot, functions["qdd"], (3,), SEED)]
    assert rel(robot.torch("qdd")(q, qd, tau), module.qdd(q, qd, tau)) == 0
    dq, dqd, Minv = robot.torch("aba_derivatives")(q, qd, tau)
    assert rel(Minv, module.Minv(q)) < RTOL


def test_the_module_needs_only_torch(tmp_path_factory):
    robot, folder, functions = learning_export(tmp_path_factory, "ur5")
    code = ("import sys\nfor m in ('symkin', 'casadi', 'sympy', 'jax'):\n    sys.modules[m] = None\n"
            f"sys.path.insert(0, {str(folder)!r})\nimport ur5_torch, torch\n"
            "print(tuple(ur5_torch.M(torch.zeros(2, 6)).shape))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "(2, 6, 6)"


def test_cli_exports_the_torch_module(tmp_path, capsys):
    rc, out, err = run(capsys, "export", "planar2r", "--out", str(tmp_path / "p"), "--target", "torch,c",
                       "--functions", "M,g", "--no-build")
    assert rc == 0, err
    files = {p.name for p in (tmp_path / "p").iterdir()}
    assert {"planar2r_torch.py", "planar2r.c", "planar2r.h"} <= files
    module = import_generated(tmp_path / "p", "planar2r_torch")
    assert tuple(module.g(torch.zeros(4, 2, dtype=torch.float64)).shape) == (4, 2)
