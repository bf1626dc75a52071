"""The physically consistent fit: a convex problem, solved by a log-det barrier method.

The problem of ``identify --method physical``, in the standard parameters ``pi`` themselves::

    minimise   |R (K pi - theta)|^2 + w |(pi - pi_0) / s|^2
    subject to J_i(pi) > 0   for every body i   (its pseudo-inertia, linear in pi)
               Ia, fv, fc >= 0 for every drive

is a convex quadratic objective over linear matrix inequalities (Wensing, Kim & Slotine 2017): it has
one minimum, and a barrier method reaches it in about a hundred Newton steps (Boyd & Vandenberghe,
*Convex Optimization*, section 11.3). symkin minimises ``t f(pi) - sum_i log det J_i - sum log d``
(``d`` the bounded drive values) by Newton's method for ``t = t_0, 20 t_0, 400 t_0, ...`` until the
duality gap ``nu / t`` (``nu = 4`` per body plus one per bounded drive value: the barrier's degree)
is below :data:`GAP` times ``max(f, 1)``: the answer is then within that of the true minimum, which no
smaller feasible set (e.g. a lower bound on a Cholesky factor's diagonal) can beat.

Writing ``J = L L^T`` instead (a Cholesky factor ``L`` as the unknowns, IPOPT) makes the problem
quartic and non-convex, and degenerate where the minimum is: a body whose pseudo-inertia the data
push towards singular (a thin link, a point-like mass) has a factor whose small diagonal entry sits at
its bound, where the derivatives of ``J`` along that row of ``L`` vanish. IPOPT then needs Hessian
regularisation at every step and creeps (the UR5: 1,000 iterations, objective still falling at
``6.6042``; this method: ``6.6034`` in 92 Newton steps).

Numerics: the unknowns are scaled by the parameters' typical sizes (:func:`~.feasible.typical`); the
objective and its gradient come from the residual ``M z - v``; its change along a step is computed
from the step (it is quadratic), not as the difference of two large values, so the line search is
exact to round-off even when ``t f`` is 1e10; the Newton systems are solved in whitened unknowns
(:func:`newton_step`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import parameters as par

#: the barrier method stops when its duality gap is below GAP * max(f, 1) (f in noise-variance units)
GAP = 1e-9
#: each barrier step multiplies t by this
GROWTH = 20.0
#: Newton's method on one barrier problem stops when half its squared decrement is below NEWTON_TOL nu:
#: ``t f + phi`` is then that close to its minimum, ``f`` within ``NEWTON_TOL nu / t`` of the central
#: path's, a millionth of the duality gap ``nu / t``
NEWTON_TOL = 1e-6
#: the most Newton steps in all (the built-in arms take 70-130)
MAX_STEPS = 500


@dataclass(frozen=True)
class Result:
    """``x``: the free values at the minimum; ``steps``: the Newton steps taken; ``f``: the objective;
    ``gap``: the duality gap bound ``nu / t`` at the end; ``converged``: the gap reached."""
    x: np.ndarray
    steps: int
    f: float
    gap: float
    converged: bool


def _unit_pseudo_inertias() -> np.ndarray:
    """``A`` (10, 4, 4): ``J(phi) = sum_k phi_k A_k`` (the pseudo-inertia is linear in the ten values)."""
    return np.array([par.pseudo_inertia(np.eye(10)[k]) for k in range(10)])


class Problem:
    """``min |M x - v|^2`` over ``x`` (``M``, ``v`` in the units of ``x``; ``scale`` the typical size of
    each value) with ``J(x[body]) > 0`` for each index list in ``bodies`` (ten values in the order of
    :func:`~.parameters.pseudo_inertia`) and ``x[j] > 0`` for ``j`` in ``bounded``.

    ``M`` must have full column rank (the physical fit's prior gives every value a row of its own)."""

    def __init__(self, bodies, bounded, M, v, scale):
        self.bodies = np.asarray(bodies, int).reshape(-1, 10)
        self.bounded = np.asarray(bounded, int)
        self.scale = np.asarray(scale, float)
        self.M = np.asarray(M, float) * self.scale          # in the scaled unknowns z = x / scale
        self.v = np.asarray(v, float)
        # J_b(z) = sum_k z[bodies[b, k]] As[b, k]
        self.As = _unit_pseudo_inertias()[None] * self.scale[self.bodies][:, :, None, None]
        self.nu = 4 * len(self.bodies) + len(self.bounded)
        R = np.linalg.qr(self.M, mode="r")
        self.Rinv = np.linalg.solve(R, np.eye(len(R)))

    def residual(self, z):
        """``M z - v``: the objective and its gradient come from it, never from ``z^T M^T M z - 2 v^T M z
        + v^T v``, whose terms are up to 1e12 times the objective (a parameter known to 1e-6 of its
        size, in units of its standard deviation)."""
        return self.M @ z - self.v

    def f(self, z):
        r = self.residual(z)
        return float(r @ r)

    def _factors(self, z):
        """The Cholesky factors of every body's ``J`` (``(bodies, 4, 4)``), or ``None`` if one is not
        positive definite."""
        J = np.einsum("bk,bkij->bij", z[self.bodies], self.As)
        try:
            return np.linalg.cholesky(J)
        except np.linalg.LinAlgError:
            return None

    def barrier_value(self, z):
        """``-sum log det J_i - sum log z_j``, or ``None`` outside the feasible set."""
        d = z[self.bounded]
        if np.any(d <= 0):
            return None
        out = -float(np.sum(np.log(d)))
        if len(self.bodies):
            C = self._factors(z)
            if C is None:
                return None
            out -= 2.0 * float(np.sum(np.log(np.diagonal(C, axis1=1, axis2=2))))
        return out if np.isfinite(out) else None

    def barrier_blocks(self, z):
        """``F`` (``(bodies, 16, 10)``): per body, ``F_b^T F_b`` is the Hessian of ``-log det J_b`` in its
        ten values and ``-F_b^T vec(I)`` its gradient: with ``J = C C^T``, ``S_k = C^-1 A_k C^-T``, the
        Hessian is ``tr(S_k S_l)`` and the gradient ``-tr S_k``, so ``F_b``'s columns are ``vec S_k``,
        formed without squaring anything (a body near singular has ``tr(S_k S_l)`` up to 1e20)."""
        Ci = np.linalg.inv(self._factors(z))
        S = np.einsum("bij,bkjl,bml->bkim", Ci, self.As, Ci)
        return S.reshape(len(self.bodies), 10, 16).transpose(0, 2, 1)


def newton_step(problem: Problem, z, t) -> tuple:
    """``(dz, decrement^2)``: Newton's step on ``t f + phi`` at ``z``.

    The Hessian ``2t M^T M + F^T F`` (see :meth:`Problem.barrier_blocks`) is solved in the whitened
    unknowns ``y = R z`` (``M = Q R``, once per problem): there the fit's Hessian is ``2t I`` however
    ill-conditioned the data (noise-free torques: ``M^T M`` spans 1e18), and only the barrier's own
    range is left, ``2t I + G^T G`` with ``G = F R^-1`` (Cholesky, diagonal equilibrated)."""
    r = problem.residual(z)
    Ri, bodies, bounded = problem.Rinv, problem.bodies, problem.bounded
    m = len(z)
    grad = 2.0 * t * (problem.M.T @ r)
    Hy = np.zeros((m, m))
    if len(bodies):
        F = problem.barrier_blocks(z)
        np.add.at(grad, bodies, -np.einsum("bsk,s->bk", F, np.eye(4).ravel()))
        G = np.einsum("bsk,bkm->bsm", F, Ri[bodies]).reshape(-1, m)
        Hy += np.einsum("sm,sn->mn", G, G)
    if len(bounded):
        d = z[bounded]
        grad[bounded] -= 1.0 / d
        G = Ri[bounded] / d[:, None]
        Hy += np.einsum("sm,sn->mn", G, G)
    Hy[np.diag_indices(m)] += 2.0 * t
    gy = Ri.T @ grad
    e = 1.0 / np.sqrt(np.diag(Hy))
    Hs = Hy * np.outer(e, e)
    for ridge in (0.0, 1e-12, 1e-9):
        # Hy >= 2t I, but a value at its bound (1/d^2 of 1e20) can leave 2t below the round-off of the
        # equilibrated matrix: a ridge of 1e-12 of its unit diagonal restores a factor
        try:
            C = np.linalg.cholesky(Hs + ridge * np.eye(m) if ridge else Hs)
            break
        except np.linalg.LinAlgError:
            C = None
    if C is None:
        dy = -np.linalg.lstsq(Hy, gy, rcond=None)[0]
    else:
        dy = -e * np.linalg.solve(C.T, np.linalg.solve(C, e * gy))
    return Ri @ dy, -float(gy @ dy)


def minimise(problem: Problem, x0) -> Result:
    """The barrier method from the strictly feasible ``x0``."""
    z = np.asarray(x0, float) / problem.scale
    phi = problem.barrier_value(z)
    if phi is None:
        raise ValueError("the starting point of the physical fit is not strictly feasible")
    f = problem.f(z)
    t = max(problem.nu, 1) / max(abs(f), 1.0)               # the gap starts at about f
    steps = 0
    converged = False
    while steps < MAX_STEPS:
        while steps < MAX_STEPS:                            # Newton's method on t f + phi
            dz, dec = newton_step(problem, z, t)
            steps += 1
            if not dec > 2 * NEWTON_TOL * problem.nu:
                break
            r, u = problem.residual(z), problem.M @ dz
            slope, curv = 2.0 * float(r @ u), 2.0 * float(u @ u)     # f(z + a dz) - f(z) = a slope + a^2 curv / 2
            a = 1.0
            while a > 1e-12:
                phi_new = problem.barrier_value(z + a * dz)
                if phi_new is not None and t * (a * slope + 0.5 * a * a * curv) + (phi_new - phi) <= -0.25 * a * dec:
                    break
                a *= 0.5
            else:
                break                                       # no progress beyond round-off
            z, phi = z + a * dz, phi_new
        f = problem.f(z)
        if problem.nu / t <= GAP * max(abs(f), 1.0):
            converged = True
            break
        t *= GROWTH
    return Result(problem.scale * z, steps, problem.f(z), problem.nu / t, converged)
