"""``symkin derive`` stays within its size budget on short inputs that used to hang (issue 24).

* A URDF chain with general ``rpy`` origins: every element of every ``A_i`` holds ``c_i``, ``s_i``
  and 1, so each element of ``T_0^n`` has up to 3^n terms; SymPy's product took 9 s at 6 joints,
  more than 90 s at 8 and 240 s at 12. The pose is now multiplied in the pipeline's bounded
  arithmetic and, over the budget, ``T_0^n``, ``J`` and ``det J`` are reported as skipped.
* ``theta: "10**100*a1"``: ``det J`` ran for minutes (SymPy's trigsimp; then the expansion of
  cos(10**100 a1) as a multiple angle of a1, one step per unit of 10**100).

No timing assertions: the budget mechanism says what it skipped, and what it derives is checked
against an independent computation (the CasADi forward kinematics, which never goes through SymPy's
simplification) at seeded random configurations, to 1e-9.
"""
from __future__ import annotations

import json
import random

import numpy as np
import pytest
import sympy as sp

import symkin
from helpers import run
from symkin.printing.trigpoly import TrigAlgebra


def rpy_chain(n: int, seed: int = 24) -> str:
    rng = random.Random(seed)
    out = ['<robot name="rpy"><link name="l0"/>']
    for i in range(1, n + 1):
        rpy = " ".join(f"{rng.uniform(-1.5, 1.5):.4f}" for _ in range(3))
        xyz = " ".join(f"{rng.uniform(-0.3, 0.3):.3f}" for _ in range(3))
        out.append(f'<link name="l{i}"/><joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                   f'<child link="l{i}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
                   '<limit lower="-2" upper="2" effort="1" velocity="1"/></joint>')
    return "".join(out) + "</robot>"


def derive_json(capsys, path, *options):
    rc, out, err = run(capsys, "derive", str(path), "--format", "json", "--quiet", *options)
    assert rc == 0, err
    return json.loads(out)


def test_an_8_joint_rpy_chain_skips_the_pose_and_says_so(capsys, tmp_path):
    path = tmp_path / "rpy8.urdf"
    path.write_text(rpy_chain(8))
    data = derive_json(capsys, path, "--fk", "--jacobian")
    assert {s["quantity"] for s in data["skipped"]} >= {"T", "J"}
    assert "T" not in data["quantities"] and "A_8" in data["quantities"]
    rc, out, _ = run(capsys, "derive", str(path), "--fk", "--quiet")
    assert rc == 0 and "T_0^8 is over the size budget (8000 terms" in out and "not derived here" in out


def test_a_short_rpy_chain_is_derived_and_equals_the_numeric_fk(capsys, tmp_path):
    path = tmp_path / "rpy3.urdf"
    path.write_text(rpy_chain(3))
    data = derive_json(capsys, path, "--fk")
    assert data["skipped"] == []
    T = sp.Matrix(data["quantities"]["T"]).applyfunc(sp.sympify)
    robot = symkin.load(str(path))
    q = sp.symbols("j1:4")
    fk = robot.numeric("fk")
    rng = np.random.default_rng(24)
    for _ in range(5):
        x = rng.uniform(-2, 2, 3)
        value = np.array(T.subs(dict(zip(q, x))).evalf(), dtype=float)
        assert np.abs(value - fk(x)).max() < 1e-9
    # the same file with a budget below its size: skipped, deterministically
    small = derive_json(capsys, path, "--fk", "--budget", "20")
    assert [s["quantity"] for s in small["skipped"]] == ["T"]


SPEC = """
name: big
convention: dh
parameters: {a1: 1.0, a2: 0.5}
joints:
  - {name: q1, type: revolute, a: a1, alpha: 0, d: 0, theta: "10**100*a1"}
  - {name: q2, type: revolute, a: a2, alpha: 0, d: 0, theta: 0}
"""


def test_a_huge_theta_offset_gives_det_j(capsys, tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(SPEC)
    data = derive_json(capsys, path, "--jacobian")
    det = next(sp.sympify(e["expr"]) for e in data["equations"] if e["name"] == "detJ")
    a1, a2, q1, q2 = sp.symbols("a1 a2 q1 q2")
    rng = random.Random(24)
    for _ in range(3):
        point = {a1: sp.Rational(rng.randint(1, 99), 37), a2: sp.Rational(rng.randint(1, 99), 41),
                 q1: sp.Rational(rng.randint(-99, 99), 43), q2: sp.Rational(rng.randint(-99, 99), 47)}
        # the two-link arm's det J = a1 a2 sin q2, whatever the offset of joint 1 (evaluated at 150 digits:
        # cos(10**100 a1) needs them)
        assert abs(sp.N(det.subs(point), 150) - sp.N((a1 * a2 * sp.sin(q2)).subs(point), 150)) < 1e-30


def test_a_huge_multiple_of_an_angle_is_an_atom():
    """cos(10**100 q) was expanded as cos(k q) for k = 10**100, one step per unit, until the budget ran out."""
    q = sp.Symbol("q")
    alg = TrigAlgebra([q], max_terms=50)
    assert len(alg.expand(sp.cos(10 ** 100 * q))) == 1
    assert len(alg.expand(sp.cos(3 * q))) == 2                # 4 c^3 - 3 c: still expanded


@pytest.mark.parametrize("name, runs", [("puma560", [[1, 2]]), ("ur5", [[1, 2, 3]]), ("planar3r", [[0, 1, 2]])])
def test_parallel_joints_found_from_the_numeric_jacobian(name, runs):
    """The textbook's parallel runs: the Puma's joints 2 and 3, the UR5's 2, 3 and 4 (0-based here)."""
    from symkin.printing.pipeline import parallel_runs
    assert parallel_runs(symkin.load(name)) == runs
