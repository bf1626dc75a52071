"""The JAX target (``symkin export --target jax``, ``robot.jax(name)``).

Every exported function of the Panda, the UR5, the allegro hand (a 16-joint tree with four tips) and a
floating-base robot (tests/helpers.py's HOPPER: q of nq = 9 entries with a unit quaternion, velocities
of nv = 8) equals CasADi's in-memory evaluation of the same function to 1e-12 relative to max(1, |value|) in
float64, for batch shapes (), (1,), (7,), (3, 5) (each state against its own CasADi call); under
``jax.jit``, ``jax.vmap`` and ``lax.scan`` the same values. Gradients are checked against symkin's
analytic derivatives, an independent construction (CasADi's symbolic differentiation of the SX graph
before code generation, against JAX's forward mode through the generated array code): ``jacfwd`` of
``tau`` equals ``rnea_derivatives``, of ``qdd`` equals ``aba_derivatives``, to 1e-9 (on the floating base
``tau`` along ``integrate(q, delta)``: the tangent-space derivative). float32 stays
within the accuracy table of docs/codegen.md. Skips, with the reason shown, when JAX is not installed.
"""
from __future__ import annotations

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from helpers import (LEARNING_ROBOTS, import_generated, learning_export, learning_inputs, one_error,
                     reference_values, run)

#: JAX, imported by the first test of this file that runs (not at collection: a worker that runs none of
#: these tests never pays for the import)
jax = jnp = None


@pytest.fixture(scope="module", autouse=True)
def _jax():
    global jax, jnp
    jax = pytest.importorskip("jax", reason="JAX is not installed (pip install 'symkin[jax]')")
    jax.config.update("jax_enable_x64", True)
    jnp = jax.numpy

SEED = 2027
BATCHES = [(), (1,), (7,), (3, 5)]
ALL_SHAPES = {"fk", "M", "tau", "qdd", "rnea_derivatives"}
RTOL = 1e-12
#: float32 results: normwise relative error bounds (docs/codegen.md, "JAX and PyTorch")
F32 = {"fk": 2e-6, "M": 2e-6, "tau": 5e-6, "qdd": 5e-4}


def rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.fixture(scope="module", params=LEARNING_ROBOTS)
def exported(request, tmp_path_factory):
    robot, folder, functions = learning_export(tmp_path_factory, request.param)
    return robot, import_generated(folder, f"{robot.name}_jax"), functions


def _outputs(y):
    return list(y) if isinstance(y, tuple) else [y]


def test_every_function_equals_casadi_for_every_batch_shape(exported):
    """Every function for the batch shape (3, 5); fk, M, tau, qdd and rnea_derivatives also for (), (1,) and
    (7,) (the shape handling is one routine of the module, shared by every function; each new shape costs
    eager JAX a compilation of every primitive, so the others are not repeated; tests/test_codegen_torch.py
    runs every function at every shape)."""
    robot, module, functions = exported
    assert module.n == robot.n and module.joint_names == list(robot.joint_names) and module.BACKEND == "jax"
    assert set(module.FUNCTIONS) == set(functions)
    for k, (key, e) in enumerate(functions.items()):
        for batch in (BATCHES if e.quantity in ALL_SHAPES else [(3, 5)]):
            args = learning_inputs(robot, e, batch, SEED + k)
            got = [np.asarray(y) for y in _outputs(getattr(module, key)(*args))]
            assert len(got) == e.n_out
            for y, o in zip(got, e.outputs):
                assert y.shape == tuple(batch) + tuple(o.shape) and y.dtype == np.float64, (key, batch, y.shape)
            for idx in np.ndindex(*batch):
                want = reference_values(e, [a[idx] for a in args])
                for y, w, o in zip(got, want, e.outputs):
                    assert rel(y[idx], w) < RTOL, (robot.name, key, o.name, batch, idx, rel(y[idx], w))


def test_eager_batches_share_one_bucket_of_compiled_operations(tmp_path_factory):
    """Un-jitted calls flatten the batch and pad it to a bucket (module._bucket: at least EAGER_BUCKET
    states, at most EAGER_BITS significant bits): after one call, batches of other shapes in the same
    bucket compile none of the function's operations again (JAX's compile events: at most the jitted
    flatten of the new shape and the slice and reshape that drop the padding; nothing at all for a NumPy
    input, flattened on the host), give each state's CasADi value (the padding is dropped), and an
    empty batch gives an empty result."""
    from jax import monitoring
    robot, folder, functions = learning_export(tmp_path_factory, "ur5")
    module = import_generated(folder, "ur5_jax")
    b = module._bucket
    assert (b(0), b(1), b(64), b(65), b(100), b(1000), b(1025)) == (0, 64, 64, 80, 112, 1024, 1280)
    for n in range(65, 5000, 7):
        assert n <= b(n) <= 1.25 * n and bin(b(n)).rstrip("0").count("1") <= module.EAGER_BITS, n
    compiles = []
    monitoring.register_event_duration_secs_listener(
        lambda event, seconds, **kw: compiles.append(event) if event.endswith("backend_compile_duration") else None)
    e = functions["M"]
    module.M(learning_inputs(robot, e, (3, 5), SEED)[0])                   # compiles the bucket of 64 states
    for batch in [(), (7,), (2, 3, 4)]:
        q = learning_inputs(robot, e, batch, SEED + len(batch))[0]
        x = jnp.asarray(q)                       # (JAX compiles the conversion of a NumPy array per shape)
        before = len(compiles)
        got = module.M(x)
        # at most the jitted _flat of the new shape, and JAX's slice and reshape that drop the padding
        assert len(compiles) - before <= 3, (batch, len(compiles) - before)
        assert got.shape == batch + (6, 6)
        before = len(compiles)               # a NumPy input is flattened and padded on the host: nothing compiles
        assert np.array_equal(module.M(q), got) and len(compiles) == before, (batch, len(compiles) - before)
        got = np.asarray(got)
        for idx in list(np.ndindex(*batch))[:3] + [tuple(d - 1 for d in batch)]:   # the last state: next to the padding
            assert rel(got[idx], reference_values(e, [q[idx]])[0]) < RTOL, (batch, idx)
    assert module.M(np.zeros((0, 6))).shape == (0, 6, 6)


def test_dispatchers_pick_the_frame_and_the_link(exported):
    robot, module, functions = exported
    q = learning_inputs(robot, functions[next(iter(functions))], (2,), SEED)[0]
    if len(robot.tips) == 1:
        for frame in ("base", "space", "body"):
            assert np.array_equal(module.jacobian(q, frame=frame), getattr(module, f"jacobian_{frame}")(q))
        with pytest.raises(ValueError, match="unknown Jacobian frame 'tool'"):
            module.jacobian(q, frame="tool")
    else:
        from symkin.quantities import link_suffix
        tip = robot.tips[1]
        assert np.array_equal(module.fk(q, link=tip), getattr(module, f"fk{link_suffix(robot, tip)}")(q))
        assert np.array_equal(module.jacobian(q, frame="body", link=tip),
                              getattr(module, f"jacobian_body{link_suffix(robot, tip)}")(q))
        with pytest.raises(ValueError, match="name one with link="):
            module.fk(q)


def _panda(tmp_path_factory):
    robot, folder, functions = learning_export(tmp_path_factory, "panda")
    return robot, import_generated(folder, f"{robot.name}_jax"), functions


def test_jit_and_vmap_give_the_same_values(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    q, qd, qdd = learning_inputs(robot, functions["tau"], (3, 5), SEED)
    eager = np.asarray(module.tau(q, qd, qdd))
    jitted = jax.jit(module.tau)
    assert rel(jitted(q, qd, qdd), eager) < RTOL
    mapped = jax.vmap(jax.vmap(module.tau))(q, qd, qdd)
    assert rel(mapped, eager) < RTOL
    # vmap with an unbatched argument, and broadcasting inside the function: (3, 5, n) with (n,)
    assert rel(jax.vmap(module.M)(q[0]), module.M(q[0])) < RTOL
    assert rel(module.tau(q, qd[0, 0], qdd), module.tau(q, np.broadcast_to(qd[0, 0], q.shape), qdd)) < RTOL
    assert rel(jax.vmap(module.tau, in_axes=(0, None, 0))(q[0], qd[0, 0], qdd[0]),
               module.tau(q[0], qd[0, 0], qdd[0])) < RTOL


def test_jacfwd_of_tau_and_qdd_equal_the_analytic_derivatives(tmp_path_factory):
    robot, folder, functions = learning_export(tmp_path_factory, "ur5")
    module = import_generated(folder, "ur5_jax")
    q, qd, qdd = learning_inputs(robot, functions["tau"], (), SEED + 10)
    # forward mode with respect to all three inputs, for tau and qdd alike: the same tangent width, so
    # un-jitted JAX compiles the operations they share once; reverse mode and grad jitted (cheaper to
    # compile as one program than operation by operation)
    dq, dqd, dqdd = jax.jacfwd(module.tau, argnums=(0, 1, 2))(q, qd, qdd)
    want = reference_values(functions["rnea_derivatives"], [q, qd, qdd])
    assert rel(dq, want[0]) < 1e-9 and rel(dqd, want[1]) < 1e-9 and rel(dqdd, want[2]) < 1e-9
    assert rel(jax.jit(jax.jacrev(module.tau, argnums=2))(q, qd, qdd), want[2]) < 1e-9   # d tau / d qdd = M
    tau = reference_values(functions["tau"], [q, qd, qdd])[0]
    dq, dqd, dtau = jax.jacfwd(module.qdd, argnums=(0, 1, 2))(q, qd, tau)
    want = reference_values(functions["aba_derivatives"], [q, qd, tau])
    assert rel(dq, want[0]) < 1e-9 and rel(dqd, want[1]) < 1e-9 and rel(dtau, want[2]) < 1e-9
    # grad of a scalar loss through a batch: the sum of the per-state gradients
    q, qd, qdd = learning_inputs(robot, functions["tau"], (4,), SEED)
    g = jax.jit(jax.grad(lambda q: jnp.sum(module.g(q) ** 2)))(q)
    for i in range(4):
        J = reference_values(functions["rnea_derivatives"], [q[i], 0 * qd[i], 0 * qdd[i]])[0]   # dg/dq
        gi = reference_values(functions["g"], [q[i]])[0]
        assert rel(g[i], 2 * J.T @ gi) < 1e-9


def test_floating_base_gradients_are_the_tangent_space_derivatives(tmp_path_factory):
    """A free-flyer (nq = 9 with a unit quaternion, nv = 8): jacfwd of tau along q (+) delta (the module's
    own integrate) at delta = 0 equals rnea_derivatives, which is taken in the tangent space (Pinocchio's
    convention; tests/test_codegen_torch.py does qdd and aba_derivatives in reverse mode); difference
    inverts integrate."""
    robot, folder, functions = learning_export(tmp_path_factory, "hopper")
    module = import_generated(folder, "hopper_jax")
    assert (module.n, module.nq, module.nv) == (robot.n, robot.nq, robot.nv) == (8, 9, 8)
    q, qd, qdd = learning_inputs(robot, functions["tau"], (), SEED + 20)
    assert abs(np.linalg.norm(q[3:7]) - 1) < 1e-12
    zero = jnp.zeros(robot.nv)
    want = reference_values(functions["rnea_derivatives"], [q, qd, qdd])
    dq = jax.jacfwd(lambda d: module.tau(module.integrate(q, d), qd, qdd))(zero)
    assert dq.shape == (8, 8) and rel(dq, want[0]) < 1e-9
    # the module's sqrt: the same values, derivative 0 at 0 (reverse mode through integrate(q, 0) is then
    # finite; tests/test_codegen_torch.py runs jacrev through it end to end)
    x = jnp.array([0.0, 2.0, 4.0])
    assert np.array_equal(module._sqrt(x), jnp.sqrt(x)) and np.isnan(module._sqrt(jnp.array(-1.0)))
    assert rel(jax.vmap(jax.grad(module._sqrt))(x), [0.0, 0.5 / np.sqrt(2.0), 0.25]) < 1e-15
    v = learning_inputs(robot, functions["integrate"], (), SEED + 21)[1]
    assert rel(module.difference(q, module.integrate(q, v)), v) < 1e-12


def test_lax_scan_integrates_like_a_python_loop(tmp_path_factory):
    """Semi-implicit Euler steps of qdd under lax.scan equal the same steps with CasADi's qdd."""
    robot, folder, functions = learning_export(tmp_path_factory, "ur5")
    module = import_generated(folder, "ur5_jax")
    q0, qd0, tau = learning_inputs(robot, functions["qdd"], (), SEED)
    dt = 1e-3

    def step(state, _):
        q, qd = state
        qd = qd + dt * module.qdd(q, qd, tau)
        return (q + dt * qd, qd), q

    (q, qd), _ = jax.lax.scan(step, (jnp.asarray(q0), jnp.asarray(qd0)), None, length=5)
    qr, qdr = q0, qd0
    for _ in range(5):
        qdr = qdr + dt * reference_values(functions["qdd"], [qr, qdr, tau])[0]
        qr = qr + dt * qdr
    assert rel(q, qr) < 1e-12 and rel(qd, qdr) < 1e-12


def test_float32_stays_within_the_documented_accuracy(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    for key, bound in F32.items():
        e = functions[key]
        args = learning_inputs(robot, e, (50,), SEED + 3)
        if key == "qdd":                     # tau of the inverse dynamics, as bench_precision does
            args[2] = np.asarray(module.tau(args[0], args[1], learning_inputs(robot, e, (50,), SEED + 4)[2] / 5))
        y32 = np.asarray(getattr(module, key)(*[a.astype(np.float32) for a in args]))
        assert y32.dtype == np.float32
        y64 = np.asarray(getattr(module, key)(*[a.astype(np.float32).astype(np.float64) for a in args]))
        axes = tuple(range(1, y64.ndim))
        err = np.abs(y32 - y64).max(axis=axes) / np.abs(y64).max(axis=axes)
        assert err.max() < bound, (key, err.max())


def test_bad_inputs_name_the_argument_and_the_shape(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    q = np.zeros(7)
    with pytest.raises(ValueError, match=r"tau\(\): qd must have shape \(\.\.\., 7\), got \(6,\)"):
        module.tau(q, np.zeros(6), q)
    with pytest.raises(ValueError, match=r"M\(\): q must have shape \(\.\.\., 7\), got \(\)"):
        module.M(np.float64(1.0))
    with pytest.raises(TypeError, match=r"M\(\): q must be a float32 or float64 array of shape \(\.\.\., 7\), "
                                         r"got dtype int64"):
        module.M(np.zeros(7, dtype=np.int64))
    with pytest.raises(TypeError, match=r"tau\(\): qdd must be a float32 or float64 array"):
        module.tau(q, q, jnp.zeros(7, dtype=jnp.int32))
    with pytest.raises(ValueError, match=r"tau\(\): qd has shape \(5, 7\): its leading dimensions \(5,\) do not "
                                         r"broadcast with those of q \(\(3,\)\); expected shape \(\.\.\., 7\)"):
        module.tau(np.zeros((3, 7)), np.zeros((5, 7)), np.zeros((3, 7)))
    with pytest.raises(TypeError, match=r"q must be an array of real numbers"):
        module.M("not a number")
    # the same checks hold under jit (shapes and dtypes are known when tracing)
    with pytest.raises(ValueError, match=r"qd must have shape \(\.\.\., 7\)"):
        jax.jit(module.tau)(q, np.zeros(6), q)
    # lists are converted; a (7,) list is one state
    assert rel(module.M(list(np.linspace(-1, 1, 7))), module.M(np.linspace(-1, 1, 7))) == 0


def test_robot_jax_in_process_equals_the_module(tmp_path_factory):
    robot, module, functions = _panda(tmp_path_factory)
    q, qd, qdd = learning_inputs(robot, functions["tau"], (3,), SEED)
    assert rel(robot.jax("tau")(q, qd, qdd), module.tau(q, qd, qdd)) == 0
    assert robot.jax("tau") is robot.jax("tau", friction=True)                # cached
    assert rel(robot.jax("jacobian", frame="body")(q), module.jacobian_body(q)) == 0
    without = robot.jax("tau", friction=False)(q, qd, qdd)
    assert rel(without[0], robot.without_friction().numeric("tau")(q[0], qd[0], qdd[0])) < RTOL
    assert rel(without[0], module.tau(q[0], qd[0], qdd[0])) > 1e-6         # the Panda's spec has friction
    import symkin
    small = symkin.load("planar2r")          # base_regressor (its base parameters take seconds for the Panda)
    Y = small.jax("base_regressor")(q[:, :2], qd[:, :2], qdd[:, :2])
    assert rel(Y[1], np.array(small.function("base_regressor")(q[1, :2], qd[1, :2], qdd[1, :2]))) < RTOL
    from symkin.errors import UserError
    with pytest.raises(UserError, match="ik_all has no JAX version"):
        robot.jax("ik_all")
    with pytest.raises(UserError, match="unknown function 'taux'"):
        robot.jax("taux")


def test_the_module_needs_only_jax(tmp_path_factory):
    """Importing and calling the generated module with symkin, CasADi and SymPy made unimportable."""
    robot, folder, functions = learning_export(tmp_path_factory, "ur5")
    code = ("import sys\nfor m in ('symkin', 'casadi', 'sympy', 'torch'):\n    sys.modules[m] = None\n"
            f"sys.path.insert(0, {str(folder)!r})\nimport ur5_jax, jax\n"
            "print(jax.jit(ur5_jax.g)(jax.numpy.zeros((2, 6))).shape)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "(2, 6)"


def test_cli_exports_the_jax_module(tmp_path, capsys):
    rc, out, err = run(capsys, "export", "planar2r", "--out", str(tmp_path / "p"), "--target", "jax",
                       "--functions", "M,tau,ik_all")
    assert rc == 0, err
    assert "ik_all is not in the jax module" in err
    files = sorted(p.name for p in (tmp_path / "p").iterdir())
    assert "planar2r_jax.py" in files and "planar2r.c" not in files and "README.md" in files
    module = import_generated(tmp_path / "p", "planar2r_jax")
    assert set(module.FUNCTIONS) == {"M", "tau"}
    rc, out, err = run(capsys, "export", "planar2r", "--out", str(tmp_path / "q"), "--target", "jaxx")
    assert rc == 2 and "unknown target 'jaxx'" in one_error(err)
    rc, out, err = run(capsys, "export", "planar2r", "--out", str(tmp_path / "r"), "--target", "jax",
                       "--precision", "single")
    assert rc == 2 and "computes in the dtype of its inputs" in one_error(err)
    assert not (tmp_path / "r").exists()


def test_blocked_evaluation_equals_casadi_and_the_closed_form(monkeypatch):
    """The large functions (BLOCK_OPS operations or more) go through a large CPU batch in blocks of BLOCK
    states with XLA's multi-output fusion on (the module's _blocked: lax.map, the last block padded). The
    planar 2R's qdd (not blocked by default) blocked, like every function, with blocks of 2 states (15 states: 8 blocks, one padded)
    equals CasADi at every state; _blocked with a small body of two outputs equals the body's closed form,
    and so do its gradients, under jit, vmap (the batch inside vmap is blocked), grad, jacfwd, lax.scan and
    in float32."""
    import symkin
    from symkin.codegen import catalog, learning
    monkeypatch.setattr(learning, "BLOCK_OPS", 0)
    monkeypatch.setattr(learning, "BLOCK_QUANTITIES", ("qdd",))
    robot = symkin.load("planar2r")
    e = catalog._one(robot, "qdd", "qdd")
    text = learning.render_array_modules(learning._context(robot), [e], ["jax"])["planar2r_jax.py"]
    assert "return _finish(_blocked(_body_qdd, (q, qd, tau,), q.shape[:-1]), batch, n)" in text
    module = {"__name__": "planar2r_jax_blocked"}
    exec(compile(text, "<planar2r_jax blocked>", "exec"), module)
    assert module["BLOCK"] == learning.BLOCK_STATES
    rng = np.random.default_rng(SEED)
    q, qd, tau = (rng.uniform(-1, 1, (3, 5, 2)) for _ in range(3))
    assert "scan[" not in str(jax.make_jaxpr(lambda *x: module["qdd"](*x))(q, qd, tau))   # flag off: one piece
    module["MULTI_OUTPUT_FUSION"] = True              # blocks are taken only with XLA's multi-output fusion
    module["BLOCK"] = 2
    assert module["BLOCK_MIN"] == learning.BLOCK_MIN_STATES
    assert "scan[" not in str(jax.make_jaxpr(lambda *x: module["qdd"](*x))(q, qd, tau))   # 15 < BLOCK_MIN states
    module["BLOCK_MIN"] = 0
    assert "scan[" in str(jax.make_jaxpr(lambda *x: module["qdd"](*x))(q, qd, tau))       # lax.map's loop

    def body(x, v):                  # two outputs, as the derivative functions have
        return jnp.sin(x) * v, (x * v[..., :1])[..., None] * jnp.ones(3)

    def f(x, v):
        return module["_blocked"](body, (x, v), x.shape[:-1])

    def checks(q, qd, tau):          # every case in one jit
        loss = lambda x: jnp.sum(f(x, qd)[0] ** 2) + jnp.sum(f(x, qd)[1])       # noqa: E731
        steps = lambda v: jax.lax.scan(lambda v, _: (v + 0.1 * f(q, v)[0], None), v, None, length=3)[0]  # noqa: E731
        return dict(qdd=module["qdd"](q, qd, tau), f=f(q, qd), vmap=jax.vmap(f)(q, qd),   # vmap: (5,) blocked
                    grad=jax.grad(loss)(q), jacfwd=jax.jacfwd(lambda x: f(x, qd[0])[0])(q[0]), scan=steps(qd),
                    f32=f(q.astype(jnp.float32), qd.astype(jnp.float32))[0])

    a = jax.jit(checks)(q, qd, tau)
    assert a["qdd"].shape == (3, 5, 2)
    for idx in np.ndindex(3, 5):
        assert rel(a["qdd"][idx], reference_values(e, [q[idx], qd[idx], tau[idx]])[0]) < RTOL, idx
    y1, y2 = np.sin(q) * qd, (q * qd[..., :1])[..., None] * np.ones(3)
    assert a["f"][0].shape == (3, 5, 2) and a["f"][1].shape == (3, 5, 2, 3)
    assert rel(a["f"][0], y1) < 1e-15 and rel(a["f"][1], y2) < 1e-15
    assert rel(a["vmap"][0], y1) < 1e-15 and rel(a["vmap"][1], y2) < 1e-15
    assert rel(a["grad"], 2 * np.sin(q) * np.cos(q) * qd ** 2 + 3 * qd[..., :1]) < 1e-14
    jac = np.zeros((5, 2, 5, 2))
    for s_, i in np.ndindex(5, 2):
        jac[s_, i, s_, i] = np.cos(q[0, s_, i]) * qd[0, s_, i]
    assert a["jacfwd"].shape == (5, 2, 5, 2) and rel(a["jacfwd"], jac) < 1e-15
    v = qd
    for _ in range(3):
        v = v + 0.1 * np.sin(q) * v
    assert rel(a["scan"], v) < 1e-15
    assert a["f32"].dtype == np.float32 and rel(a["f32"], y1) < 1e-6


def test_blocked_functions_equal_casadi_and_their_derivatives(monkeypatch):
    """The generated functions themselves through the blocked path (by default only qdd and
    rnea_derivatives are blocked; here the planar 2R with every function blocked, BLOCK = 4, multi-output fusion taken as on, BLOCK_REF_OPS made small so that the larger
    functions take blocks of BLOCK >> 1 = 2 states and M, the smallest, of 4): M, tau, qdd and
    rnea_derivatives equal CasADi at every state for the batch shapes (), (1,) (below two blocks: one
    piece), (7,) and (3, 5) (M one piece at 7; otherwise as many blocks as the function's block size
    gives, the last padded), jitted and un-jitted (un-jitted batches are padded to 64 states, so they are
    always blocked here). Through the blocks: jacfwd of tau over a batch of 7 states
    has rnea_derivatives' d tau / d q in its diagonal blocks and exact zeros elsewhere (no state, padding
    included, reaches another's result); the reverse-mode gradient of a weighted sum of qdd with respect
    to tau is Minv^T w per state (aba_derivatives); vmap over 3 rows of 5 blocked states, three
    semi-implicit Euler steps under lax.scan (against CasADi's qdd) and float32 (docs/codegen.md's bound)
    give the same values."""
    import symkin
    from symkin.codegen import catalog, learning
    monkeypatch.setattr(learning, "BLOCK_OPS", 0)
    robot = symkin.load("planar2r")
    functions = {e.key: e for e in catalog.collect(robot, ["M", "tau", "qdd", "rnea_derivatives", "aba_derivatives"])}
    text = learning.render_array_modules(learning._context(robot), list(functions.values()), ["jax"])["planar2r_jax.py"]
    assert [k for k in functions if f"_blocked(_body_{k}," in text] == ["rnea_derivatives"]   # BLOCK_QUANTITIES
    monkeypatch.setattr(learning, "BLOCK_QUANTITIES", tuple(functions))
    # the rule: 1,632 operations 256 states, the Panda's rnea_derivatives (4,340) 128, aba_derivatives (7,344) 64
    assert [learning.block_shift(k) for k in (1000, 1632, 2300, 2400, 4340, 7344)] == [0, 0, 0, 1, 1, 2]
    monkeypatch.setattr(learning, "BLOCK_REF_OPS", 27)       # planar 2R: M 7 operations, the others 43-54
    text = learning.render_array_modules(learning._context(robot), list(functions.values()), ["jax"])["planar2r_jax.py"]
    module = {"__name__": "planar2r_jax_all_blocked"}
    exec(compile(text, "<planar2r_jax all blocked>", "exec"), module)
    module["MULTI_OUTPUT_FUSION"] = True
    module["BLOCK"] = 4
    module["BLOCK_MIN"] = 0
    keys = ("M", "tau", "qdd", "rnea_derivatives")
    block = {}
    for key in keys:
        call = f"_blocked(_body_{key}, ({', '.join(functions[key].in_names)},), q.shape[:-1]"
        assert call in text, key
        block[key] = 4 >> (1 if call + ", 1)" in text else 0)
    assert block == {"M": 4, "tau": 2, "qdd": 2, "rnea_derivatives": 2}
    for k, batch in enumerate(BATCHES):
        for key in keys:
            e, f = functions[key], module[key]
            n = math.prod(batch)
            args = learning_inputs(robot, e, batch, SEED + 30 + k)
            loops = re.findall(r"scan\[.*?length=(\d+)", str(jax.make_jaxpr(f)(*args)), re.S)
            assert loops == ([str(-(-n // block[key]))] if n >= 2 * block[key] else []), (key, batch, loops)
            jitted, eager = _outputs(jax.jit(f)(*args)), _outputs(f(*args))
            for y, z, o in zip(jitted, eager, e.outputs):
                assert y.shape == z.shape == tuple(batch) + tuple(o.shape), (key, batch, o.name)
            for idx in np.ndindex(*batch):
                want = reference_values(e, [a[idx] for a in args])
                for y, z, w, o in zip(jitted, eager, want, e.outputs):
                    assert rel(y[idx], w) < RTOL and rel(z[idx], w) < RTOL, (key, o.name, batch, idx)
    q, qd, qdd = learning_inputs(robot, functions["tau"], (7,), SEED + 40)
    tau = np.array([reference_values(functions["tau"], [q[i], qd[i], qdd[i]])[0] for i in range(7)])
    w = np.random.default_rng(SEED + 41).uniform(-1, 1, (7, 2))
    qdd_ = module["qdd"]

    def euler(q, qd):
        def step(state, _):
            q, qd = state
            qd = qd + 1e-3 * qdd_(q, qd, tau)
            return (q + 1e-3 * qd, qd), None
        return jax.lax.scan(step, (q, qd), None, length=3)[0]

    a = jax.jit(lambda q, qd, qdd, tau: dict(
        jac=jax.jacfwd(lambda x: module["tau"](x, qd, qdd))(q),
        grad=jax.grad(lambda t: jnp.sum(w * qdd_(q, qd, t)))(tau),
        euler=euler(q, qd)))(q, qd, qdd, tau)
    assert a["jac"].shape == (7, 2, 7, 2)
    for i in range(7):
        dtau_dq = reference_values(functions["rnea_derivatives"], [q[i], qd[i], qdd[i]])[0]
        assert rel(a["jac"][i, :, i, :], dtau_dq) < 1e-9, i
        minv = reference_values(functions["aba_derivatives"], [q[i], qd[i], tau[i]])[2]
        assert rel(a["grad"][i], minv.T @ w[i]) < 1e-9, i
    off = np.asarray(a["jac"]).copy()
    off[np.arange(7), :, np.arange(7), :] = 0
    assert not off.any()
    qr, qdr = q.copy(), qd.copy()
    for _ in range(3):
        qdr = qdr + 1e-3 * np.array([reference_values(functions["qdd"], [qr[i], qdr[i], tau[i]])[0] for i in range(7)])
        qr = qr + 1e-3 * qdr
    assert rel(a["euler"][0], qr) < RTOL and rel(a["euler"][1], qdr) < RTOL
    q, qd, tau = learning_inputs(robot, functions["qdd"], (3, 5), SEED + 42)
    assert rel(jax.jit(jax.vmap(qdd_))(q, qd, tau), qdd_(q, qd, tau)) < RTOL
    y32 = np.asarray(jax.jit(module["tau"])(*[x.astype(np.float32) for x in (q, qd, tau)]))
    y64 = np.asarray(module["tau"](*[x.astype(np.float32).astype(np.float64) for x in (q, qd, tau)]))
    assert y32.dtype == np.float32
    assert (np.abs(y32 - y64).max(axis=-1) / np.abs(y64).max(axis=-1)).max() < F32["tau"]


def test_divisions_are_reciprocals_within_one_ulp_of_the_division():
    """JAX: every division by a value that is not a constant is a multiplication by the module's _recip, which
    traced is Newton's method (XLA:CPU ends a fusion at each division): the planar 2R's jitted qdd lowers to
    a program with no division and equals CasADi. _recip under jit, float64 and float32, against XLA's own
    jitted division (the same flush of subnormals): within 1 ulp over every binade, subnormal arguments and
    results included; +-0 -> +-inf, +-inf -> +-0, NaN -> NaN exactly; eager it is the division itself; its
    derivative is -(1/x)^2 (grad, and jacfwd of the jitted function)."""
    import symkin
    from symkin.codegen import catalog, learning
    robot = symkin.load("planar2r")
    e = catalog._one(robot, "qdd", "qdd")
    text = learning.render_array_modules(learning._context(robot), [e], ["jax"])["planar2r_jax.py"]
    body = text.split("def _body_qdd(")[1]
    assert "_recip(" in body and " / w" not in body
    module = {"__name__": "planar2r_jax_recip"}
    exec(compile(text, "<planar2r_jax recip>", "exec"), module)
    q, qd, tau = learning_inputs(robot, e, (5,), SEED)
    lowered = jax.jit(module["qdd"]).lower(q, qd, tau).as_text()
    assert "divide" not in lowered
    got = np.asarray(jax.jit(module["qdd"])(q, qd, tau))
    for i in range(5):
        assert rel(got[i], reference_values(e, [q[i], qd[i], tau[i]])[0]) < RTOL, i
    recip = module["_recip"]
    rng = np.random.default_rng(SEED)
    for dtype, lo, hi in ((np.float64, -1074, 1024), (np.float32, -149, 128)):
        mags = np.ldexp(rng.uniform(1, 2, 20000), rng.integers(lo, hi, 20000)).astype(dtype)
        specials = np.array([0.0, np.inf, np.nan, 1.0, 2.0, 0.5, 3.0, np.finfo(dtype).max, np.finfo(dtype).tiny,
                             np.finfo(dtype).smallest_subnormal], dtype=dtype)
        x = np.concatenate([mags, specials, -mags, -specials]).astype(dtype)
        want = np.asarray(jax.jit(lambda v: 1.0 / v)(jnp.asarray(x)))
        y = np.asarray(jax.jit(recip)(jnp.asarray(x)))
        assert y.dtype == dtype
        exact = ~np.isfinite(want) | (want == 0) | ~np.isfinite(y) | (y == 0)
        assert np.array_equal(y[exact], want[exact], equal_nan=True), x[exact][y[exact] != want[exact]][:5]
        assert np.array_equal(np.signbit(y), np.signbit(want))
        ulp = np.abs(y[~exact].astype(np.float64) - want[~exact]) / np.spacing(np.abs(want[~exact])).astype(np.float64)
        assert ulp.max() <= 1.0, (dtype, ulp.max(), x[~exact][np.argmax(ulp)])
        assert np.array_equal(np.asarray(recip(jnp.asarray(x))), np.asarray(1.0 / jnp.asarray(x)), equal_nan=True)
    x = rng.uniform(0.1, 10, 9) * rng.choice([-1, 1], 9)
    g = jax.grad(lambda v: jnp.sum(recip(v) * jnp.arange(1.0, 10.0)))(jnp.asarray(x))
    assert rel(g, -np.arange(1.0, 10.0) / x ** 2) < 1e-15
    jac = jax.jacfwd(jax.jit(recip))(jnp.asarray(x))
    assert rel(jac, np.diag(-1 / x ** 2)) < 1e-15


def test_sine_and_cosine_are_libm_accurate_with_their_derivatives():
    """The module's float64 _sin and _cos (a Cody-Waite reduction and Cephes' polynomials, which XLA fuses and
    vectorises with the function) against 60-digit values from mpmath: within 1 ulp of 1 up to |x| = 1e9, also
    at the quadrant boundaries; NaN beyond 1e9 and at inf / NaN; the same values jitted and eager; derivatives
    cos and -sin (first and second order); float32 is jnp.sin / jnp.cos itself."""
    import mpmath
    import symkin
    from symkin.codegen import catalog, learning
    robot = symkin.load("planar2r")
    text = learning.render_array_modules(learning._context(robot), [catalog._one(robot, "M", "M")],
                                         ["jax"])["planar2r_jax.py"]
    body = text.split("def _body_M(")[1]
    assert "_cos(" in body and "jnp.cos(" not in body           # M of the 2R: cos q2
    module = {"__name__": "planar2r_jax_trig"}
    exec(compile(text, "<planar2r_jax trig>", "exec"), module)
    sin, cos = module["_sin"], module["_cos"]
    rng = np.random.default_rng(SEED)
    x = np.concatenate([rng.uniform(-a, a, 300) for a in (1.0, 4.0, 10.0, 1e3, 1e6, 1e9)]
                       + [np.arange(-16, 17) * (math.pi / 4), np.array([0.0, -0.0, 1e9, -1e9, 5e-324, 1e-300])])
    with mpmath.workdps(60):
        want_s = np.array([float(mpmath.sin(mpmath.mpf(v))) for v in x])
        want_c = np.array([float(mpmath.cos(mpmath.mpf(v))) for v in x])
    for f, want in ((sin, want_s), (cos, want_c)):
        eager, jitted = np.asarray(f(jnp.asarray(x))), np.asarray(jax.jit(f)(jnp.asarray(x)))
        assert eager.dtype == np.float64 and np.array_equal(eager, jitted)
        assert np.abs(eager - want).max() <= 2.3e-16
    beyond = jnp.asarray([1.0000001e9, -3e12, math.inf, -math.inf, math.nan])
    assert np.isnan(np.asarray(sin(beyond))).all() and np.isnan(np.asarray(cos(beyond))).all()
    # derivatives: forward and reverse mode, second order
    pts = jnp.asarray(x[:50])
    assert np.array_equal(np.asarray(jax.vmap(jax.grad(sin))(pts)), np.asarray(cos(pts)))
    assert np.array_equal(np.asarray(jax.vmap(jax.jacfwd(cos))(pts)), -np.asarray(sin(pts)))
    assert np.array_equal(np.asarray(jax.vmap(jax.grad(jax.grad(sin)))(pts)), -np.asarray(sin(pts)))
    x32 = jnp.asarray(x[:300], dtype=jnp.float32)
    assert sin(x32).dtype == jnp.float32
    assert np.array_equal(np.asarray(sin(x32)), np.asarray(jnp.sin(x32)))
    assert np.array_equal(np.asarray(cos(x32)), np.asarray(jnp.cos(x32)))
