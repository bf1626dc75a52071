"""The barrier method of the physical fit (``symkin.identification.consistent``) against closed forms.

* One body, the objective ``|J(x) - J_t|_F^2`` (the pseudo-inertia is a linear bijection of the ten
  values): the minimum over ``J >= 0`` is ``J_t`` with its negative eigenvalues set to zero, the
  Frobenius-nearest positive semidefinite matrix (Higham 1988) -- random ``J_t`` with one, two and
  three negative eigenvalues, random positive definite ``J_t`` (then the minimum is ``J_t`` itself);
* bounded values ``min |x - a|^2``, ``x >= 0``: ``max(a, 0)``;
* two bodies and bounds with a random full-rank ``M`` and an interior minimum: ordinary least squares;
* the reported duality gap bounds the distance of the objective to the closed-form minimum.
Seeds fixed; tolerances stated at each assertion.
"""
from __future__ import annotations

import numpy as np
import pytest

from symkin.identification import consistent
from symkin.identification import parameters as par

#: the linear map of the ten values to vec(J): 16 x 10
VEC_J = np.array([par.pseudo_inertia(np.eye(10)[k]).ravel() for k in range(10)]).T


def _random_symmetric(rng, eigenvalues):
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    return (Q * np.asarray(eigenvalues, float)) @ Q.T


def _values(J):
    return np.asarray(par.from_pseudo_inertia(J), float)


def _start():
    return _values(np.eye(4))


@pytest.mark.parametrize("negative", [0, 1, 2, 3])
def test_one_body_is_the_nearest_positive_semidefinite_pseudo_inertia(negative):
    rng = np.random.default_rng(10 + negative)
    for _ in range(5):
        w = np.sort(rng.uniform(0.05, 2.0, 4))
        w[:negative] *= -1
        Jt = _random_symmetric(rng, w)
        problem = consistent.Problem([list(range(10))], [], VEC_J, Jt.ravel(), np.ones(10))
        res = consistent.minimise(problem, _start())
        assert res.converged
        lam, V = np.linalg.eigh(Jt)
        want = (V * np.maximum(lam, 0.0)) @ V.T
        got = par.pseudo_inertia(res.x)
        # 4e-11 measured (duality gap 1e-10); a gap of 1e-3 misses by 1e-4
        assert np.abs(got - want).max() <= 1e-7 * np.abs(want).max(), (got - want)
        assert np.linalg.eigvalsh(got)[0] > 0
        f_min = float(np.sum((want - Jt) ** 2))
        assert f_min - 1e-12 <= res.f <= f_min + res.gap + 1e-12


def test_bounded_values_are_clipped_at_zero():
    rng = np.random.default_rng(3)
    a = rng.normal(size=8)
    a[:3] = [-1.0, -1e-3, 2.0]
    problem = consistent.Problem([], list(range(8)), np.eye(8), a, np.ones(8))
    res = consistent.minimise(problem, np.ones(8))
    assert res.converged
    assert np.abs(res.x - np.maximum(a, 0)).max() <= 1e-6
    assert np.all(res.x > 0)


def test_an_interior_minimum_is_the_least_squares_solution():
    rng = np.random.default_rng(4)
    x_true = np.concatenate([_values(_random_symmetric(rng, rng.uniform(1, 2, 4))) for _ in range(2)]
                            + [rng.uniform(0.5, 1.0, 3)])
    M = rng.normal(size=(40, 23)) * np.logspace(0, 6, 23)         # columns six decades apart
    v = M @ x_true + 1e-3 * rng.normal(size=40)
    ls = np.linalg.lstsq(M, v, rcond=None)[0]
    problem = consistent.Problem([range(10), range(10, 20)], [20, 21, 22], M, v, np.ones(23))
    res = consistent.minimise(problem, np.concatenate([_start(), _start(), np.ones(3)]))
    assert res.converged
    assert np.abs(res.x - ls).max() <= 1e-6 * np.abs(ls).max()


def test_an_infeasible_start_is_refused():
    problem = consistent.Problem([list(range(10))], [], VEC_J, np.eye(4).ravel(), np.ones(10))
    with pytest.raises(ValueError, match="strictly feasible"):
        consistent.minimise(problem, _values(-np.eye(4)))



# ----------------------------------------------------------------------------
# minimise_exact: min |(x - x_prior) / scale|^2 subject to A x = c, J >= 0, bounds


def test_exact_bounded_values_are_the_projection_onto_a_simplex():
    """``min |x - a|^2``, ``x1 + x2 + x3 = 3``, ``x >= 0`` (``a = (2, -1, 2)``): the Euclidean projection onto
    the simplex, ``max(a - tau, 0)`` with ``tau = 0.5`` (Duchi et al. 2008): ``(1.5, 0, 1.5)`` within 1e-6;
    the equality to 1e-12."""
    res = consistent.minimise_exact(np.zeros((0, 10), int), [0, 1, 2], [[1.0, 1.0, 1.0]], [3.0], np.ones(3),
                                    [2.0, -1.0, 2.0], [1.0, 1.0, 1.0])
    assert res.feasible and res.w is None
    assert np.allclose(res.x, [1.5, 0.0, 1.5], atol=1e-6) and abs(res.x.sum() - 3.0) <= 1e-12


def test_exact_one_body_with_a_given_mass_changes_the_mass_alone():
    """One body, ``A x = c`` fixing its mass at 2 (the prior's body has mass 1, ``J`` positive definite):
    the prior's values with mass 2 (``J + e4 e4^T`` stays positive definite), within 1e-7."""
    x0 = _values(np.diag([0.3, 0.2, 0.1, 1.0]))
    A = np.eye(10)[:1]
    res = consistent.minimise_exact([list(range(10))], [], A, [2.0], np.ones(10), x0, x0)
    want = x0.copy()
    want[0] = 2.0
    assert res.feasible and np.allclose(res.x, want, atol=1e-7) and res.x[0] == pytest.approx(2.0, abs=1e-12)


@pytest.mark.parametrize("mass,drive,blocking", [(-1.0, 1.0, [1.0]), (1.0, -1.0, [0.0, 1.0]),
                                                 (-1.0, -1.0, None)])
def test_exact_infeasible_has_a_farkas_certificate_resting_on_what_blocks(mass, drive, blocking):
    """One body and one bounded value, ``A x = c`` fixing the body's mass and the value: no feasible ``x``
    when either is negative. The certificate ``w``: ``A^T w`` on the body is ``tr(Z A_k)`` with ``Z``
    positive semidefinite, ``>= 0`` on the value, ``w c < 0``; it rests on the negative one alone
    (``share`` 1 and 0 within 2e-3, phase I's stopping gap; a value fixed at 1 needs no barrier and has
    no share) or on both."""
    x0 = np.r_[_values(np.eye(4)), 1.0]
    A = np.zeros((2, 11))
    A[0, 0] = A[1, 10] = 1.0
    c = np.array([mass, drive])
    res = consistent.minimise_exact([list(range(10))], [10], A, c, np.ones(11), x0, x0)
    assert not res.feasible and res.margin < 0 and res.w is not None
    g = A.T @ res.w
    # tr(Z A_k) = g_k: the only nonzero is g_0 = Z_44 (A_0 = e4 e4^T); the rest of Z is 0
    assert np.all(np.abs(g[1:10]) <= 1e-12 * np.abs(g).max())
    assert g[0] >= 0 and g[10] >= 0 and res.w @ c < 0
    assert np.abs(A @ res.x - c).max() <= 1e-12
    if blocking is not None:
        assert np.allclose(res.share, blocking, atol=2e-3)
    else:
        assert np.all(res.share > 0.01)
