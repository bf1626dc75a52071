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

:func:`minimise_exact` is the same barrier method with ``K pi = theta`` as an equality constraint (the
search of ``ls``/``wls --out`` for a physical model with exactly the estimates): the equality is
eliminated with a null-space basis, a phase I finds a strictly feasible point or proves with a Farkas
certificate that none exists, and names what the proof rests on.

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


_SYM = np.array([(np.outer(np.eye(4)[i], np.eye(4)[j]) + np.outer(np.eye(4)[j], np.eye(4)[i])) / (1 + (i == j))
                 for i in range(4) for j in range(i, 4)])        # a basis of the symmetric 4x4 matrices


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
    if problem.barrier_value(z) is None:
        raise ValueError("the starting point of the physical fit is not strictly feasible")

    def change(z, dz, t):                 # t (f(z + a dz) - f(z)) = a slope + a^2 curv / 2
        u = problem.M @ dz
        return 2.0 * t * float(problem.residual(z) @ u), 2.0 * t * float(u @ u)

    t = max(problem.nu, 1) / max(abs(problem.f(z)), 1.0)    # the gap starts at about f
    z, steps, converged, t = barrier_method(z, t, problem.nu, lambda z, t: newton_step(problem, z, t),
                                            problem.barrier_value, change, problem.f)
    return Result(problem.scale * z, steps, problem.f(z), problem.nu / t, converged)


def barrier_method(z, t, nu, newton, barrier, change, f, tol=GAP, stop=None, enough=None):
    """The barrier method's loops, for both problems: Newton's method on ``t f + phi`` (``newton(z, t)``:
    the step and its squared decrement; ``barrier(z)``: ``phi``, ``None`` outside the domain;
    ``change(z, dz, t)``: ``(slope, curv)`` of the exact quadratic ``t (f(z + a dz) - f(z))``) with a
    backtracking line search, then ``t`` grown by :data:`GROWTH` until the duality gap ``nu / t`` is below
    ``tol max(|f|, 1)``; ``stop(z)`` ends it after any step, ``enough(z, t, gap)`` after a centring.
    Returns ``(z, steps, converged, t)``."""
    phi = barrier(z)
    steps = 0
    while steps < MAX_STEPS:
        while steps < MAX_STEPS:                            # Newton's method on t f + phi
            dz, dec = newton(z, t)
            steps += 1
            if not dec > 2 * NEWTON_TOL * nu:
                break
            slope, curv = change(z, dz, t)
            a = 1.0
            while a > 1e-12:
                phi_new = barrier(z + a * dz)
                if phi_new is not None and a * slope + 0.5 * a * a * curv + (phi_new - phi) <= -0.25 * a * dec:
                    break
                a *= 0.5
            else:
                break                                       # no progress beyond round-off
            z, phi = z + a * dz, phi_new
            if stop is not None and stop(z):
                return z, steps, True, t
        if nu / t <= tol * max(abs(f(z)), 1.0) or (enough is not None and enough(z, t, nu / t)):
            return z, steps, True, t
        t *= GROWTH
    return z, steps, False, t


# ----------------------------------------------------------------------------
# exactly given base parameters: K pi = theta as an equality constraint

#: phase I stops once every constraint holds with this margin (``J_b >= margin T_b``, ``d >= margin s``)
FEASIBLE_MARGIN = 1e-6
#: phase I's least violation below this is round-off: the feasible set meets ``A x = c`` on its boundary
#: only (a body the base parameters force singular), and that point is feasible
BOUNDARY = 1e-9
#: phase I stops, when its ``s > 0``, once its duality gap is below ``PROVED_GAP s`` (then ``s* > 0``: no
#: feasible point) and its certificate passes: a constraint that does not block then carries at most about
#: that fraction of the certificate (the refusal names those above 1%)
PROVED_GAP = 1e-3
#: the Farkas certificate's tolerance (relative to its largest value): its dual point is that of a
#: centring to NEWTON_TOL, whose stationarity holds to about 1e-6
CERTIFICATE_TOL = 1e-6
#: phase I's pull towards the start (relative to its objective, the margin): keeps its Newton systems
#: regular along values no constraint bounds (a drive's offset)
PHASE1_PULL = 1e-8


@dataclass(frozen=True)
class ExactResult:
    """``x``: meets the equality to round-off; ``feasible``: strictly feasible (else ``x`` is the exact point
    of least violation, ``margin`` below 0 by how much: ``J_b + |margin| T_b`` singular for the bodies
    that block); ``steps``: Newton steps of both phases; ``w`` (infeasible only): the multiplier of
    ``A x = c`` at phase I's end, a certificate that no feasible ``x`` exists (Farkas): with ``g = A^T w``,
    each body's ``Z_b`` (``g[body] = (tr(Z_b A_k))_k``) is positive semidefinite, ``g[bounded] >= 0``,
    ``g`` is 0 elsewhere and ``w c < 0``, so a feasible ``x`` would give ``0 <= sum_b tr(Z_b J_b(x)) +
    g[bounded] x[bounded] = w A x = w c < 0``; ``share``: how much of the certificate rests on each body
    (``tr(Z_b T_b)``) and then each bounded value (``g_j``), fractions of their sum: the constraints that
    block (``None`` when the certificate did not pass its test: ``x`` is still the least violation); the
    bounded values are :attr:`bounded`, without those that ``A x = c`` fixes at 0 or above."""
    x: np.ndarray
    feasible: bool
    margin: float
    steps: int
    w: np.ndarray | None = None
    share: np.ndarray | None = None
    bounded: np.ndarray | None = None


def _affine_minimise(J0, D, d0, G, M, v, g, u0, stop=None, tol=GAP, enough=None):
    """The barrier method on an affine problem in ``u``: minimise ``|M u - v|^2 + g u`` subject to
    ``J0[b] + sum_j u_j D[b, j] > 0`` and ``d0 + G u > 0``, from the strictly feasible ``u0``;
    ``stop(u)`` ends it early, and so does ``enough(u, t, gap)`` after a centring. Returns
    ``(u, steps, converged, t)``."""
    nb, nd = len(J0), len(d0)
    nu = 4 * nb + nd
    u = np.asarray(u0, float).copy()

    def value(u):
        d = d0 + G @ u
        if np.any(d <= 0):
            return None
        out = -float(np.sum(np.log(d)))
        if nb:
            try:
                C = np.linalg.cholesky(J0 + np.einsum("j,bjkl->bkl", u, D))
            except np.linalg.LinAlgError:
                return None
            out -= 2.0 * float(np.sum(np.log(np.diagonal(C, axis1=1, axis2=2))))
        return out if np.isfinite(out) else None

    def fval(u):
        r = M @ u - v
        return float(r @ r) + float(g @ u)

    if value(u) is None:
        raise ValueError("the starting point of the exact physical fit is not strictly feasible")

    def newton(u, t):
        r = M @ u - v
        grad = t * (2.0 * M.T @ r + g)
        H = 2.0 * t * (M.T @ M)
        if nb:
            Ci = np.linalg.inv(np.linalg.cholesky(J0 + np.einsum("j,bjkl->bkl", u, D)))
            S = np.einsum("bij,bnjl,bml->bnim", Ci, D, Ci).reshape(nb, len(u), 16)
            grad -= np.einsum("bns,s->n", S, np.eye(4).ravel())
            F = S.transpose(1, 0, 2).reshape(len(u), -1)
            H += F @ F.T
        if nd:
            d = d0 + G @ u
            grad -= G.T @ (1.0 / d)
            Gd = G / d[:, None]
            H += Gd.T @ Gd
        e = 1.0 / np.sqrt(np.maximum(np.diag(H), 1e-300))
        try:
            C = np.linalg.cholesky(H * np.outer(e, e))
            du = -e * np.linalg.solve(C.T, np.linalg.solve(C, e * grad))
        except np.linalg.LinAlgError:
            du = -np.linalg.lstsq(H, grad, rcond=None)[0]
        return du, -float(grad @ du)

    def change(u, du, t):
        q = M @ du
        return t * (2.0 * float((M @ u - v) @ q) + float(g @ du)), 2.0 * t * float(q @ q)

    t = max(nu, 1) / max(abs(fval(u)), 1.0)
    return barrier_method(u, t, nu, newton, value, change, fval, tol=tol, stop=stop, enough=enough)


def minimise_exact(bodies, bounded, A, c, scale, x_prior, x_start) -> ExactResult:
    """``min |(x - x_prior) / scale|^2`` subject to ``A x = c`` exactly, ``J(x[body]) > 0`` for each index
    list in ``bodies`` and ``x[j] > 0`` for ``j`` in ``bounded`` (Boyd & Vandenberghe 10.1.2, 11.4).

    The equality is eliminated: ``x = x_p + N y`` (``N`` an orthonormal basis of the null space of ``A``
    in the scaled unknowns ``x / scale``, ``x_p`` the solution nearest ``x_start``). Phase I: minimise
    ``s`` over ``(y, s)`` with ``J_b(x) + s T_b > 0`` (``T_b = diag(i, i, i, m)``: the body's typical
    mass, a second moment of a sixth of its typical ``XX + YY + ZZ`` in every direction) and ``x_j / scale_j + s > 0``,
    from ``y = 0`` and an ``s`` that makes every constraint hold; it stops once ``s <= -``
    :data:`FEASIBLE_MARGIN` (a strictly feasible point: phase II, the barrier method on the prior
    alone in ``y``) or at the minimum ``s* > -FEASIBLE_MARGIN``: ``s* > 0`` proves that no strictly
    feasible ``x`` has ``A x = c``, and ``x`` is then the exact point of least violation (``s*`` within
    :data:`BOUNDARY` of 0: the feasible set touches ``A x = c`` on its boundary, and ``x`` is that point)."""
    bodies = np.asarray(bodies, int).reshape(-1, 10)
    bounded = np.asarray(bounded, int)
    scale = np.asarray(scale, float)
    As = _unit_pseudo_inertias()[None] * scale[bodies][:, :, None, None]     # J_b(z), z = x / scale
    Az = np.asarray(A, float) * scale
    rows = np.linalg.norm(Az, axis=1)
    rows = np.where(rows > 0, rows, 1.0)
    U, sv, Vt = np.linalg.svd(Az / rows[:, None])
    rank = int(np.sum(sv > sv[0] * 1e-12)) if len(sv) else 0
    N = Vt[rank:].T
    zs = np.asarray(x_start, float) / scale
    cz = np.asarray(c, float) / rows
    # the solution of A z = c nearest z_start (least squares if c is not in the range)
    Ar = Az / rows[:, None]
    zp = zs + Vt[:rank].T @ ((U[:, :rank].T @ (cz - Ar @ zs)) / sv[:rank])
    m = len(zs)
    ny = N.shape[1]
    # a bounded value that the equality fixes at 0 or above (a base parameter of one drive value alone, set
    # to 0) needs no barrier: it would put every exact point on the boundary
    fixed = np.abs(N[bounded]).max(axis=1, initial=0.0) <= 1e-12
    bounded = bounded[~(fixed & (zp[bounded] >= -1e-12))]
    J0 = np.einsum("bk,bkij->bij", zp[bodies], As)
    D = np.einsum("bkn,bkij->bnij", N[bodies], As)          # (bodies, ny, 4, 4)
    d0, G = zp[bounded], N[bounded]
    zpr = np.asarray(x_prior, float) / scale
    # phase I in (y, s)
    # T_b = diag(i, i, i, m): a body of the typical mass whose second moment is i in every direction
    T = np.array([np.diag([(scale[b[4]] + scale[b[7]] + scale[b[9]]) / 6.0] * 3 + [scale[b[0]]])
                  for b in bodies]).reshape(-1, 4, 4)
    need = 0.0
    for Jb, Tb in zip(J0, T):
        Li = np.linalg.inv(np.linalg.cholesky(Tb))
        need = max(need, -float(np.linalg.eigvalsh(Li @ Jb @ Li.T)[0]))
    if len(d0):
        need = max(need, -float(d0.min()))
    s0 = need + 1.0
    D1 = np.concatenate([D, T[:, None]], axis=1)
    G1 = np.column_stack([G, np.ones(len(bounded))])
    w1 = np.sqrt(PHASE1_PULL / m)
    M1 = np.column_stack([w1 * N, np.zeros(m)])
    v1 = w1 * (zpr - zp)
    g1 = np.r_[np.zeros(ny), 1.0]
    unit = np.array([[np.trace(Ak @ E) for E in _SYM] for Ak in _unit_pseudo_inertias()])   # tr(Z A_k)

    def certificate(u, t):
        """``(w, shares)`` from phase I's dual point at ``u`` (``Z_b = (J_b + s T_b)^-1 / t``, ``l_j = 1 / (t
        (d_j + s))``: ``g = sum_b A_b^*(Z_b) + l`` lies in the range of ``A^T``), or ``None`` unless ``w``
        passes the Farkas test (``Z_b`` recomputed from ``A^T w``); ``shares``: ``tr(Z_b T_b)`` per body and
        ``l_j`` per bounded value, in fractions of their sum."""
        z, s = zp + N @ u[:ny], float(u[-1])
        gz = np.zeros(m)
        if len(bodies):
            Z = np.linalg.inv(np.einsum("bk,bkij->bij", z[bodies], As) + s * T) / t
            np.add.at(gz, bodies, np.einsum("bij,bkij->bk", Z, As))
        if len(bounded):
            np.add.at(gz, bounded, 1.0 / (t * (z[bounded] + s)))
        wr = np.linalg.lstsq(Ar.T, gz, rcond=None)[0]
        g = Ar.T @ wr
        Zs = np.array([np.einsum("k,kij->ij", np.linalg.solve(unit * scale[b][:, None], g[b]), _SYM) for b in bodies])
        lam = g[bounded]
        big = max([np.abs(np.linalg.eigvalsh(Zb)).max() for Zb in Zs] + [np.abs(lam).max(initial=0.0), 1e-300])
        other = np.setdiff1d(np.arange(m), np.r_[bodies.ravel(), bounded])
        ok = (all(np.linalg.eigvalsh(Zb)[0] >= -CERTIFICATE_TOL * big for Zb in Zs)
              and np.all(lam >= -CERTIFICATE_TOL * big) and np.all(np.abs(g[other]) <= CERTIFICATE_TOL * big)
              and wr @ cz < -CERTIFICATE_TOL * np.linalg.norm(wr) * np.linalg.norm(cz))
        if not ok:
            return None
        share = np.r_[[np.trace(Zb @ Tb) for Zb, Tb in zip(Zs, T)], np.maximum(lam, 0.0)]
        return wr / rows, share / share.sum()

    found = []

    def enough(u, t, gap):
        if gap > PROVED_GAP * u[-1]:
            return False
        cert = certificate(u, t)
        if cert is not None:
            found[:] = [cert]
        return cert is not None

    u, steps1, _, t = _affine_minimise(J0, D1, d0, G1, M1, v1, g1, np.r_[np.zeros(ny), s0],
                                       stop=lambda u: u[-1] <= -FEASIBLE_MARGIN, tol=1e-12, enough=enough)
    y, s = u[:ny], float(u[-1])
    if s >= 0.0:
        cert = found[0] if found else certificate(u, t)
        w, share = cert if cert is not None else (None, None)
        return ExactResult(scale * (zp + N @ y), s <= BOUNDARY, -s, steps1, w, share, bounded)
    y, steps2, _, _ = _affine_minimise(J0, D, d0, G, N, zpr - zp, np.zeros(ny), y)
    return ExactResult(scale * (zp + N @ y), True, -s, steps1 + steps2, bounded=bounded)
