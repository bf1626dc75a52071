"""Exported code of a floating-base robot (a small spec with a free base and a spherical joint):
the generated C through the Python module equals the CasADi functions, single states and batches,
with configurations of nq entries and velocities of nv; the CLI's error lines for bad q."""
from __future__ import annotations

import numpy as np
import pytest

import symkin
from helpers import import_generated, one_error, run

SPEC = """name: floater
convention: dh
base: {floating: true, link: {mass: 2.0, com: [0.01, 0, 0], inertia: [0.02, 0.03, 0.04, 0, 0, 0]}}
joints:
  - {name: s1, type: spherical, a: 0.3, alpha: 0, d: 0.1, theta: 0,
     link: {mass: 1.0, com: [-0.15, 0, 0], inertia: [0.01, 0.02, 0.02, 0, 0, 0]}}
  - {name: q2, type: revolute, a: 0.25, alpha: 0.4, d: 0, theta: 0,
     link: {mass: 0.7, com: [-0.1, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}}
"""
FUNCTIONS = "M,tau,integrate,difference"


def test_cli_floating_errors(capsys, tmp_path):
    spec = tmp_path / "floater.yaml"
    spec.write_text(SPEC)
    robot = symkin.load(str(spec))
    q = ",".join(str(x) for x in robot.neutral())
    rc, out, err = run(capsys, "eval", str(spec), "tau", "--q", q, "--qd", ",".join(["0"] * 10),
                       "--qdd", ",".join(["0"] * 10), "--json")
    assert rc == 0 and '"nq": 12' in out and '"nv": 10' in out
    bad = list(robot.neutral())
    bad[6] = 0.5
    rc, _, err = run(capsys, "eval", str(spec), "M", "--q", ",".join(map(str, bad)))
    assert rc == 2 and "norm 0.5" in one_error(err) and "root_joint" in err
    rc, _, err = run(capsys, "eval", str(spec), "M", "--q", ",".join(["0"] * 10))
    assert rc == 2 and "nq = 12" in one_error(err)
    rc, _, err = run(capsys, "eval", str(spec), "tau", "--q", q, "--qd", ",".join(["0"] * 12), "--qdd", "0")
    assert rc == 2 and "nv = 10" in one_error(err)
    # the exported IK (one chain of 1-DoF joints) on a floating robot: one line (ik was an internal CasADi
    # shape error, ik_all blamed the joint count); nothing written
    for functions in ("ik", "ik_all", "M,ik"):
        rc, _, err = run(capsys, "export", str(spec), "--out", str(tmp_path / "ik"), "--functions", functions)
        assert rc == 2 and "multi-DoF joints (nq = 12, nv = 10)" in one_error(err), err
        assert not (tmp_path / "ik").exists()


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("floater")
    spec = d / "floater.yaml"
    spec.write_text(SPEC)
    out = d / "out"
    from symkin.cli import main
    assert main(["export", str(spec), "--out", str(out), "--target", "c,python", "--functions", FUNCTIONS]) == 0
    return symkin.load(str(spec)), import_generated(out, "floater"), out


def test_module_equals_casadi(exported):
    robot, mod, out = exported
    assert (mod.n, mod.nq, mod.nv) == (robot.n, robot.nq, robot.nv) == (10, 12, 10)
    assert "#define FLOATER_NQ 12" in (out / "floater.h").read_text()
    rng = np.random.default_rng(2)
    Q = np.array([robot.random_configuration(rng) for _ in range(5)])
    V, A = rng.normal(size=(2, 5, robot.nv))
    for name, args in (("M", (Q,)), ("tau", (Q, V, A)), ("integrate", (Q, V))):
        f = robot.numeric(name, **({"friction": True} if name == "tau" else {}))
        batch = getattr(mod, name)(*args)
        assert batch.shape[0] == 5
        for k in range(5):
            ref = f(*(a[k] for a in args))
            assert np.abs(getattr(mod, name)(*(a[k] for a in args)) - ref).max() < 1e-12, name
            assert np.abs(batch[k] - ref).max() < 1e-12, name
    Q1 = np.array([robot.random_configuration(rng) for _ in range(5)])
    v = mod.difference(Q, Q1)
    assert np.abs(mod.integrate(Q, v)[:, :3] - Q1[:, :3]).max() < 1e-12
