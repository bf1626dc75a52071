"""Helpers several test files share: the CLI in-process, the one-error-line rule, importing a generated
module with a chosen backend, and Pinocchio's configuration of symkin's joint vector."""
from __future__ import annotations

import importlib.util
import os

import numpy as np

from symkin.cli import main

#: a 3R arm with two continuous joints (no limits): the exported IK must wrap them into (-pi, pi]
WHEEL3 = ("name: wheel3\nconvention: dh\njoints:\n"
          "  - {name: q1, type: revolute, a: 0.5, alpha: pi/2, d: 0.3, theta: 0}\n"
          "  - {name: q2, type: revolute, a: 0.4, alpha: 0, d: 0, theta: 0, limits: [-2, 2]}\n"
          "  - {name: q3, type: revolute, a: 0.3, alpha: 0, d: 0, theta: 0}\n")


def run(capsys, *argv):
    """``symkin ARGV`` in-process: ``(exit code, stdout, stderr)``."""
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def one_error(err):
    """``err`` is exactly one ``error:`` line and no internal error (symkin's rule for bad input)."""
    assert err.startswith("error: ") and err.count("\n") == 1 and "internal error" not in err, err
    return err


def import_generated(folder, name, backend=None):
    """The generated module ``folder/name.py`` imported afresh, with ``SYMKIN_BACKEND=backend`` while it
    loads (``"ctypes"`` forces the ctypes fallback; ``None``/``""``: the extension when built)."""
    old = os.environ.get("SYMKIN_BACKEND")
    os.environ["SYMKIN_BACKEND"] = backend or ""
    try:
        spec = importlib.util.spec_from_file_location(f"{name}_{backend or 'auto'}_{id(folder)}", folder / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        if old is None:
            os.environ.pop("SYMKIN_BACKEND")
        else:
            os.environ["SYMKIN_BACKEND"] = old
    return module


def pinocchio_state(robot, model, q):
    """Pinocchio's configuration of symkin's ``q`` and the index of each coordinate in its velocity vector."""
    import pinocchio as pin
    qp = pin.neutral(model)
    cols = []
    for i, j in enumerate(robot.coordinates):
        jm = model.joints[model.getJointId(j.name)]
        if jm.nq == 2:                       # continuous joint: (cos, sin)
            qp[jm.idx_q:jm.idx_q + 2] = [np.cos(q[i]), np.sin(q[i])]
        else:
            qp[jm.idx_q] = q[i]
        cols.append(jm.idx_v)
    return qp, np.array(cols)


#: the ur5 export tests/test_codegen_batch.py and tests/test_codegen_derivatives.py share (built once a session)
UR5_WITH_DERIVATIVES = ('fk', 'jacobian', 'M', 'C', 'g', 'tau', 'qdd', 'rnea_derivatives', 'aba_derivatives', 'Minv', 'dtau_dq', 'jacobian_dot')
UR5_CFLAGS = "-O2 -Wall -Wextra -Werror"
_EXPORTS = {}


def export_ur5(tmp_path_factory, functions, cflags="-O1 -Wall -Wextra -Werror"):
    """The built-in ur5 exported and built: :func:`export_builtin`."""
    return export_builtin(tmp_path_factory, "ur5", functions, cflags)


#: the panda export tests/test_codegen_ships.py and tests/test_codegen_venv.py share (built once a run)
PANDA_FUNCTIONS = ("fk", "jacobian", "M", "C", "g", "tau", "qdd", "ik")
PANDA_CFLAGS = "-O2 -Wall -Wextra -Werror"


def export_builtin(tmp_path_factory, robot_name, functions, cflags):
    """The built-in robot ``robot_name`` exported (the default targets) and built into a folder:
    ``(folder, ExportResult)``, made once per test run for each (robot, functions, cflags), whatever the
    number of pytest-xdist workers (``run_once.once``) -- callers must not change the folder; skips
    without a C compiler and make."""
    key = (robot_name, tuple(functions), cflags)
    if key not in _EXPORTS:
        _EXPORTS[key] = _export_builtin(tmp_path_factory, robot_name, tuple(functions), cflags)
    return _EXPORTS[key]


def _export_builtin(tmp_path_factory, robot_name, functions, cflags):
    import hashlib
    import pickle
    import shutil

    import pytest

    import symkin
    from run_once import once
    from symkin.codegen import export as ex
    if ex.find_compiler() is None or shutil.which("make") is None:
        pytest.skip("no C compiler / make")

    def build(folder):
        res = ex.export(symkin.load(robot_name), folder / robot_name, functions=list(functions), cflags=cflags)
        (folder / "result.pickle").write_bytes(pickle.dumps(res))

    tag = hashlib.sha256(repr((functions, cflags)).encode()).hexdigest()[:16]
    folder = once(tmp_path_factory, f"export-{robot_name}-{tag}", build)
    res = pickle.loads((folder / "result.pickle").read_bytes())
    assert f"lib{robot_name}.so" in res.built
    return folder / robot_name, res


#: a two-link arm with a payload mass m and a length l left free (parameters without a value: the exported
#: functions take them as their last input p)
PAYLOAD = ("name: payload\nconvention: dh\nparameters: {m: null, l: null}\ngravity: [0, -9.81, 0]\njoints:\n"
           "  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0,"
           " link: {mass: 2, com: [-0.5, 0, 0], inertia: [0, 0.1, 0.1, 0, 0, 0]}}\n"
           "  - {name: q2, type: revolute, a: l, alpha: 0, d: 0, theta: 0,"
           " link: {mass: m, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}}\n")
PAYLOAD_CFLAGS = "-O2 -Wall -Wextra -Werror"


def export_payload(tmp_path_factory):
    """PAYLOAD exported (C and Python, the default functions, PAYLOAD_CFLAGS) and built once per test run
    (``run_once.once``), shared by tests/test_codegen.py and tests/test_codegen_batch_builds.py: the folder
    (callers must not change it)."""
    import symkin
    from run_once import once
    from symkin.codegen import export as ex

    def build(root):
        (root / "payload.yaml").write_text(PAYLOAD)
        ex.export(symkin.load(str(root / "payload.yaml")), root / "out", targets=["c", "python"],
                  cflags=PAYLOAD_CFLAGS)
    return once(tmp_path_factory, "export-payload", build) / "out"


def cached_make(folder, command, cc):
    """``command`` (``make ...`` with its variables) run in ``folder`` through symkin's build cache
    (:func:`symkin.toolchain.cached_build`, the one ``SYMKIN_CACHE`` of the run): keyed by the bytes of the
    folder's sources (.c, .h, .inc, Makefile), the command and the compiler ``cc``'s version, so a build
    of the same key in this or an earlier run is copied instead of compiled again. The files the build
    adds (not the objects) and its stderr are kept; returns that stderr (a failed build fails the test
    with it; nothing is cached then)."""
    import shutil
    from pathlib import Path

    import pytest

    from symkin import toolchain
    folder = Path(folder)
    sources = sorted(p.name for p in folder.iterdir() if p.suffix in (".c", ".h", ".inc") or p.name == "Makefile")
    before = {p.name for p in folder.iterdir()}

    def outputs(built):
        return [p.name for p in Path(built).iterdir()
                if p.is_file() and p.name not in before and p.suffix != ".o"]
    sh = shutil.which("sh") or "/bin/sh"
    try:
        toolchain.cached_build(folder, sources, "test_make", [sh, "-c", '"$@" 2> make.stderr', "sh", *command],
                               cc, outputs)
    except toolchain.BuildFailed:
        err = folder / "make.stderr"
        pytest.fail(f"{' '.join(command)} failed:\n" + (err.read_text()[-3000:] if err.exists() else ""))
    return (folder / "make.stderr").read_text()


#: a batch result equals the single-state one to this fraction of the result's largest entry (the vector
#: kernels run CasADi's instructions in CasADi's order; only their sin/cos, <= 1 ulp, and FMA contraction
#: differ: observed ~1e-15)
BATCH_RTOL = 1e-12


def assert_batch_close(batch, single, err_msg=""):
    """``batch`` (one state's result from a batch call) equals ``single`` to ``BATCH_RTOL`` of the largest
    entry of ``single`` (at least 1)."""
    single = np.asarray(single)
    scale = max(1.0, float(np.max(np.abs(single), initial=0.0)))
    np.testing.assert_allclose(batch, single, rtol=0, atol=BATCH_RTOL * scale, err_msg=err_msg)


#: the robots and functions of the JAX/PyTorch exports tests/test_codegen_jax.py and test_codegen_torch.py share
LEARNING_ROBOTS = ("panda", "ur5", "allegro", "hopper")
LEARNING_FUNCTIONS = {
    "panda": ["fk", "jacobian", "M", "C", "g", "tau", "qdd", "jacobian_dot", "dtau_dq", "dtau_dqd", "dqdd_dq",
              "dqdd_dqd", "dqdd_dtau", "Minv", "rnea_derivatives", "aba_derivatives", "regressor"],
    "ur5": ["fk", "jacobian", "M", "C", "g", "tau", "qdd", "rnea_derivatives", "aba_derivatives", "regressor"],
    "allegro": ["fk", "jacobian", "M", "C", "g", "tau", "qdd", "rnea_derivatives"],
    # a floating base (HOPPER below): q has nq = 9 entries (a unit quaternion), qd, qdd, tau nv = 8
    "hopper": ["fk", "jacobian", "M", "tau", "qdd", "rnea_derivatives", "aba_derivatives", "integrate", "difference"],
}
ALLEGRO = "allegro_hand_description/urdf/allegro_right_hand.urdf"
_LEARNING = {}


def learning_export(tmp_path_factory, robot_name):
    """``(robot, folder, {key: Exported})``: the robot exported with ``--target jax,torch`` (no C, nothing
    built), written once per session and shared by the JAX and PyTorch tests."""
    if robot_name not in _LEARNING:
        import symkin
        from symkin.codegen import catalog
        from symkin.codegen import export as ex
        if robot_name == "allegro":
            import robot_data
            robot = symkin.load(str(robot_data.urdf(ALLEGRO)))
        elif robot_name == "hopper":
            spec = tmp_path_factory.mktemp("hopper") / "hopper.yaml"
            spec.write_text(HOPPER)
            robot = symkin.load(str(spec))
        else:
            robot = symkin.load(robot_name)
        out = tmp_path_factory.mktemp("learning") / robot.name
        functions = LEARNING_FUNCTIONS[robot_name]
        ex.export(robot, out, targets=["jax", "torch"], functions=functions)
        exported = {e.key: e for e in catalog.collect(robot, functions)}
        _LEARNING[robot_name] = (robot, out, exported)
    return _LEARNING[robot_name]


def reference_values(exported, args):
    """CasADi's in-memory values of an exported function at one state: a list of arrays of the outputs' shapes."""
    out = exported.function(*[np.asarray(a, dtype=float) for a in args])
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.array(o).reshape(s.shape) for o, s in zip(out, exported.outputs)]


def learning_inputs(robot, exported, batch, seed):
    """Random inputs of ``exported`` with leading shape ``batch``: q within the limits (or [-pi, pi]; on a
    floating base ``robot.random_configuration``: unit quaternions), the others in [-1, 1] (tau: the
    inverse dynamics' scale, [-5, 5])."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    args = []
    for name, size in zip(exported.in_names, exported.in_sizes):
        if name in ("q", "q1") and robot.nq != robot.n:
            count = int(np.prod(batch, dtype=int))
            args.append(np.array([robot.random_configuration(rng) for _ in range(count)]).reshape(tuple(batch) + (size,)))
        elif name in ("q", "q1"):
            args.append(rng.uniform(lo, hi, tuple(batch) + (size,)))
        else:
            args.append(rng.uniform(-1, 1, tuple(batch) + (size,)) * (5.0 if name == "tau" else 1.0))
    return args


#: a floating base carrying a 2R leg (the floating-base tests' small robot: derive, eval --input, identify)
HOPPER = """name: hopper
convention: dh
base: {floating: true, link: {mass: 2.0, com: [0.01, 0.02, -0.03], inertia: [0.02, 0.03, 0.04, 0.001, 0, 0.002]}}
joints:
  - {name: q1, type: revolute, a: 0.3, alpha: 1.2, d: 0.1, theta: 0,
     link: {mass: 1.0, com: [-0.15, 0.01, 0], inertia: [0.01, 0.02, 0.02, 0, 0, 0]}}
  - {name: q2, type: revolute, a: 0.25, alpha: 0.4, d: 0, theta: 0,
     link: {mass: 0.7, com: [-0.1, 0, 0.02], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}}
"""


def floating_states(robot, seed, count):
    """``(Q, V, A)``: ``count`` seeded random configurations of ``robot`` (unit quaternions: ``(count, nq)``)
    and rates, accelerations in [-2, 2] (``(count, nv)``)."""
    rng = np.random.default_rng(seed)
    Q = np.array([robot.random_configuration(rng) for _ in range(count)])
    V, A = rng.uniform(-2, 2, (2, count, robot.nv))
    return Q, V, A


def floating_log(folder, spec_text, seed, count, file="log.csv", torques=False):
    """A floating robot written as ``folder/hopper.yaml`` and a CSV log ``folder/FILE`` of ``count`` seeded
    states (:func:`floating_states`), with its exact torques when ``torques`` (the base wrench rows
    included): ``(spec path, robot, (Q, V, A[, T]))``."""
    import symkin
    from symkin.identification.data import write_csv
    spec = folder / "hopper.yaml"
    spec.write_text(spec_text)
    robot = symkin.load(str(spec))
    Q, V, A = floating_states(robot, seed, count)
    blocks = {"q": Q, "qd": V, "qdd": A}
    if torques:
        tau = robot.numeric("tau")
        blocks["tau"] = np.array([tau(q, v, a) for q, v, a in zip(Q, V, A)])
    write_csv(folder / file, np.arange(count) * 0.01, blocks)
    return spec, robot, tuple(blocks.values())


#: talos's feet (held where they stand) and hands (the targets) in the multi-target IK tests and benches
TALOS_FEET = ["left_sole_link", "right_sole_link"]
TALOS_HANDS = ["gripper_left_base_link", "gripper_right_base_link"]


def talos_reach_configurations(robot, rng, count):
    """``(q0, [q, ...])``: talos standing (neutral, pelvis at 1.05 m) and ``count`` configurations with its arm
    and torso joints drawn within their limits and +-1.5 rad, the rest as in ``q0`` (their hand poses are
    reachable with the feet where they are)."""
    lo, hi = np.array(robot.lower), np.array(robot.upper)
    upper = [7 + k - 1 for k, name in enumerate(robot.joint_names) if name.startswith(("arm_", "torso_"))]
    q0 = robot.neutral()
    q0[2] = 1.05
    out = []
    for _ in range(count):
        q = q0.copy()
        q[upper] = rng.uniform(np.maximum(lo[upper], -1.5), np.minimum(hi[upper], 1.5))
        out.append(q)
    return q0, out


def log_columns(t, **blocks):
    """``{"t": t, "q_1": ..., "q_n": ..., ...}``: a log's columns as symkin names them (``NAME_1..NAME_n``,
    1-based), from ``(N, n)`` arrays by name -- for writing Parquet or NPZ logs."""
    out = {"t": t}
    for k, a in blocks.items():
        for i in range(a.shape[1]):
            out[f"{k}_{i + 1}"] = a[:, i]
    return out
