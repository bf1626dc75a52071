"""Every rigid-body and kinematics function runs on the three engines and gives the same numbers.

Each function of :mod:`symkin.lie` and :mod:`symkin.kinematics` is evaluated (a) with NumPy floats,
(b) as a CasADi SX graph evaluated at the same numbers, (c) with SymPy on the numbers (exact
branch selection) and, at generic points, (d) with SymPy on symbols substituted afterwards. The
special points of the piecewise definitions (angle 0, angle near pi, gimbal lock) are included
for (a)-(c): there the engines must take the same branch. Tolerance 1e-9 (round-off of
different but equivalent formulas, well above 1e-15).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

import symkin
from symkin import kinematics as kin
from symkin import lie
from symkin.engines import CASADI, NUMPY, SYMPY

TOL = 1e-9


def _flat(x):
    if isinstance(x, (tuple, list)):
        return np.concatenate([_flat(e) for e in x])
    if isinstance(x, sp.MatrixBase) or isinstance(x, sp.Basic):
        return np.array(sp.Matrix([x]) if isinstance(x, sp.Basic) else x, dtype=float).reshape(-1, order="F")
    if isinstance(x, (ca.SX, ca.DM)):
        return np.array(ca.DM(x)).reshape(-1, order="F")
    return np.asarray(x, dtype=float).reshape(-1, order="F")


def _rot(rng):
    return lie.exp_so3(rng.normal(size=3), NUMPY)


def _samples():
    rng = np.random.default_rng(2024)
    Rs = [_rot(rng) for _ in range(3)]
    Rs.append(np.eye(3))                                        # angle 0
    Rs.append(lie.exp_so3(np.array([0.0, 0.0, math.pi - 1e-5]), NUMPY))    # near pi
    Rs.append(lie.exp_so3(np.array([1.0, 2.0, -0.5]) / math.sqrt(5.25) * (math.pi - 2e-4), NUMPY))
    Rs.append(lie.rpy_to_matrix(0.3, math.pi / 2, -0.4, NUMPY))  # gimbal lock (rpy)
    Rs.append(lie.zyz_to_matrix(0.3, 0.0, 0.2, NUMPY))          # theta = 0 (zyz)
    Rs.append(lie.zyz_to_matrix(0.3, math.pi, 0.2, NUMPY))      # theta = pi (zyz)
    return Rs


ROTATION_FUNCTIONS = {
    "log_so3": lambda R, E: lie.log_so3(R, E),
    "matrix_to_rpy": lambda R, E: lie.matrix_to_rpy(R, E),
    "matrix_to_zyz": lambda R, E: lie.matrix_to_zyz(R, E),
    "matrix_to_quaternion": lambda R, E: lie.matrix_to_quaternion(R, E),
    "log_se3": lambda R, E: lie.log_se3(lie.transform(R, E.column([0.3, -0.2, 0.5]) if E is not NUMPY
                                                      else np.array([[0.3], [-0.2], [0.5]]), E), E),
}


def _on_engines(fn, x, generic=True):
    """``fn(x, E)`` on NumPy, CasADi (evaluated), SymPy numbers, and SymPy symbols (when ``generic``)."""
    x = np.asarray(x, dtype=float)
    out = {"numpy": _flat(fn(x, NUMPY))}
    X = ca.SX.sym("x", *x.shape) if x.ndim == 2 else ca.SX.sym("x", x.shape[0])
    f = ca.Function("f", [X], [ca.vertcat(*[ca.vec(ca.SX(e)) for e in _tuple(fn(X, CASADI))])])
    out["casadi"] = np.array(f(x)).reshape(-1)
    out["sympy"] = _flat(fn(sp.Matrix(x.tolist()) if x.ndim == 2 else sp.Matrix(x.tolist()), SYMPY))
    if generic:
        syms = sp.Matrix(*x.shape, lambda i, j: sp.Symbol(f"x{i}{j}", real=True)) if x.ndim == 2 else \
            sp.Matrix([sp.Symbol(f"x{i}", real=True) for i in range(x.shape[0])])
        vals = dict(zip(list(syms), x.reshape(-1).tolist()))
        res = fn(syms, SYMPY)
        out["sympy symbolic"] = _flat(tuple(sp.Matrix([e]).subs(vals).evalf() if not isinstance(e, sp.MatrixBase)
                                            else e.subs(vals).evalf() for e in _tuple(res)))
    return out


def _tuple(x):
    return tuple(x) if isinstance(x, tuple) else (x,)


@pytest.mark.parametrize("name", list(ROTATION_FUNCTIONS))
def test_rotation_functions_agree_on_all_engines(name):
    fn = ROTATION_FUNCTIONS[name]
    for k, R in enumerate(_samples()):
        res = _on_engines(fn, R, generic=k < 3)
        ref = res["numpy"]
        for engine, v in res.items():
            assert np.max(np.abs(v - ref)) < TOL, (name, k, engine, v, ref)


VECTOR_FUNCTIONS = {
    "exp_so3": lambda w, E: lie.exp_so3(w, E),
    "exp_se3": lambda V, E: lie.exp_se3(V, E),
    "hat": lambda w, E: lie.hat(w[0:3, 0:1] if not isinstance(w, np.ndarray) else w[0:3], E),
    "wedge": lambda V, E: lie.wedge(V, E),
    "ad": lambda V, E: lie.ad(V, E),
    "rpy_to_matrix": lambda a, E: lie.rpy_to_matrix(a[0], a[1], a[2], E),
    "zyz_to_matrix": lambda a, E: lie.zyz_to_matrix(a[0], a[1], a[2], E),
    "rpy_rate_matrix": lambda a, E: lie.rpy_rate_matrix(a[0], a[1], a[2], E),
    "zyz_rate_matrix": lambda a, E: lie.zyz_rate_matrix(a[0], a[1], a[2], E),
    "quaternion_to_matrix": lambda a, E: lie.quaternion_to_matrix(
        [a[0], a[1], a[2], a[3]] if not isinstance(a, np.ndarray) else a[0:4] / np.linalg.norm(a[0:4]), E),
    "screw_to_twist": lambda a, E: lie.screw_to_twist([a[0], a[1], a[2]], [a[3], a[4], a[5]], pitch=0.1, engine=E),
    "exp_twist": lambda a, E: lie.exp_twist(lie.screw_to_twist([0.0, 0.6, 0.8], [a[0], a[1], a[2]], pitch=0.05,
                                                               engine=E), a[3], E),
    "adjoint_of_exp": lambda V, E: lie.adjoint(lie.exp_se3(V, E), E),
    "se3_inverse_of_exp": lambda V, E: lie.se3_inverse(lie.exp_se3(V, E), E),
}


@pytest.mark.parametrize("name", list(VECTOR_FUNCTIONS))
def test_vector_functions_agree_on_all_engines(name):
    fn = VECTOR_FUNCTIONS[name]
    rng = np.random.default_rng(5)
    points = [rng.normal(size=6) for _ in range(3)] + [np.array([0.1, 0.2, 0.3, 0.0, 0.0, 0.0])]
    for k, x in enumerate(points):
        if name == "quaternion_to_matrix":
            x = np.concatenate([x[:4] / np.linalg.norm(x[:4]), x[4:]])
        res = _on_engines(fn, x, generic=k < 3)
        ref = res["numpy"]
        for engine, v in res.items():
            assert np.max(np.abs(v - ref)) < TOL, (name, k, engine)


def test_special_branches_are_the_right_ones():
    """At the special points, the value is the mathematically right one (not only the same on all engines)."""
    assert np.allclose(lie.log_so3(np.eye(3), NUMPY), 0)
    w = np.array([0.0, 0.0, math.pi - 1e-5])
    assert np.allclose(lie.log_so3(lie.exp_so3(w, NUMPY), NUMPY).ravel(), w, atol=1e-9)
    roll, pitch, yaw = lie.matrix_to_rpy(lie.rpy_to_matrix(0.3, math.pi / 2, -0.4, NUMPY), NUMPY)
    assert roll == 0 and abs(pitch - math.pi / 2) < 1e-12
    assert np.allclose(lie.rpy_to_matrix(roll, pitch, yaw, NUMPY), lie.rpy_to_matrix(0.3, math.pi / 2, -0.4, NUMPY))
    assert np.allclose(lie.exp_se3(np.array([0.1, 0.2, 0.3, 0, 0, 0]), NUMPY)[:3, 3], [0.1, 0.2, 0.3])


def test_casadi_matrices_are_built_as_their_rows_say():
    """CASADI.matrix (scalars: one vertcat, reshaped) and CASADI.const (numbers: one conversion) build what
    the rows stacked entry by entry are (CasADi's horzcat of each row, vertcat of the rows): the same
    entries, shapes and sparsity; blocks (a column vector in a row) keep horzcat's meaning; a SymPy matrix
    with a free parameter goes entry by entry."""
    x = ca.SX.sym("x", 4)
    cases = [[[x[0], 2.0, x[1] * x[2]], [0, x[3], -1.5]], [[x[0]], [x[1]], [3.0]], [[x[2], x[3]]],
             [[ca.SX(1, 1), x[0]], [x[1], ca.DM(2.0)]], [[1.0, 2.0], [3.0, 4.0]]]
    for rows in cases:
        got, want = CASADI.matrix(rows), ca.vertcat(*[ca.horzcat(*row) for row in rows])
        assert got.shape == want.shape and got.sparsity() == want.sparsity() and str(got) == str(want), rows
    v = ca.SX.sym("v", 2)
    assert CASADI.matrix([[v, x[:2]]]).shape == (2, 2)                  # blocks: horzcat of two columns
    assert CASADI.matrix([[v, ca.SX()]]).shape == (2, 1)                 # a column and an empty block: 2 x 1
    a = sp.Symbol("a")
    m = sp.Matrix([[1, 0, sp.sqrt(2) / 2], [0, sp.Rational(3, 2), -3]])
    got = CASADI.const(m)
    assert isinstance(got, ca.SX) and got.shape == (2, 3) and got.is_dense()
    assert np.array_equal(np.array(ca.DM(got)), np.array(m.evalf(), dtype=float))
    sym = CASADI.const(m + sp.Matrix([[a, 0, 0], [0, 0, 0]]), {a: x[0]})
    assert str(sym[0, 0]) == str(1 + x[0]) and float(ca.DM(sym[1, 2])) == -3.0


@pytest.mark.parametrize("name", ["planar3r", "stanford", "puma560", "panda"])
def test_kinematics_agree_on_all_engines(name):
    """FK of every frame, the Jacobians in three frames, J-dot, the analytic Jacobian and the PoE FK."""
    robot = symkin.load(name)
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n)
    chains = {"numpy": kin.compile_chain(robot, NUMPY), "sympy": robot.chain(numeric=True)}
    Q = ca.SX.sym("q", robot.n)
    QD = ca.SX.sym("qd", robot.n)
    cx = kin.compile_chain(robot, CASADI)

    def quantities(chain, q, qd):
        out = {"frames": kin.frames(chain, q)[1] + [kin.forward_kinematics(chain, q)]}
        for f in ("base", "space", "body"):
            out[f"J_{f}"] = kin.jacobian(chain, q, f)
        out["J_a"] = kin.analytic_jacobian(chain, q, "rpy")
        out["poe"] = kin.poe_forward_kinematics(chain, q, "body")
        return out

    ref = {k: _flat(v) for k, v in quantities(chains["numpy"], list(q), list(qd)).items()}
    vals = dict(zip(list(robot.q), q.tolist()))
    # SymPy on symbols, then the numbers: exact but slow beyond a few joints (the analytic Jacobian's
    # symbolic inverse of B); the bigger arms are checked on SymPy numbers
    sym = quantities(chains["sympy"], list(robot.q) if robot.n <= 3 else list(q), list(robot.qd))
    for k, v in sym.items():
        got = _flat([sp.Matrix(m).subs(vals).evalf() for m in (v if isinstance(v, list) else [v])])
        assert np.max(np.abs(got - ref[k])) < TOL, (name, k, "sympy")
    cas = quantities(cx, Q, QD)
    for k, v in cas.items():
        f = ca.Function("f", [Q], [ca.vertcat(*[ca.vec(m) for m in (v if isinstance(v, list) else [v])])])
        assert np.max(np.abs(np.array(f(q)).reshape(-1) - ref[k])) < TOL, (name, k, "casadi")
    Jd = kin.jacobian_derivative(cx, Q, QD, "base")
    Jd_sym = kin.jacobian_derivative(chains["sympy"], robot.q, robot.qd, "base")
    f = ca.Function("f", [Q, QD], [Jd])
    # the numbers put in by xreplace (subs matches patterns: 10 s on the Panda's J-dot, same values)
    sub = {s: sp.Float(x) for s, x in zip(list(robot.q) + list(robot.qd), q.tolist() + qd.tolist())}
    assert np.max(np.abs(np.array(f(q, qd)) - np.array(Jd_sym.xreplace(sub).evalf(), dtype=float))) < TOL
