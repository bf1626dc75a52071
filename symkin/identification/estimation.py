"""Estimating the parameters from samples: least squares, weighted least squares, physically consistent.

With ``W`` the base regressor stacked over the samples (``N n x b``) and ``y`` the stacked torques:

* ``ls``: ``theta = argmin |W theta - y|^2``; covariance ``sigma^2 (W^T W)^-1`` with
  ``sigma^2 = |r|^2 / (N n - b)``;
* ``wls``: each joint's rows weighted by ``1 / sigma_j``, ``sigma_j^2`` the variance of that joint's
  ordinary residuals (Gautier's weighting: joints with noisier torques count less); covariance
  ``s^2 (W^T G^2 W)^-1`` with ``s^2`` the weighted residual variance;
* ``physical``: the full standard parameters ``pi`` (ten per body, the drive parameters), constrained
  to be physically consistent -- each body's pseudo-inertia ``J = [[Sigma, h], [h^T, m]]`` positive
  definite (positive mass, the rotational inertia about the centre of mass positive definite and
  satisfying the triangle inequalities; Wensing, Kim & Slotine 2017), ``Ia, fv, fc >= 0``: a convex
  problem in ``pi``, solved by a log-det barrier method (:mod:`~symkin.identification.consistent`).
  The fit term is the ``wls`` criterion written in the base parameters,
  ``(K pi - theta_wls)^T W^T G^2 W (K pi - theta_wls) / s^2`` (equal to ``|G (W K pi - y)|^2 / s^2`` up
  to a constant: one standard deviation costs one), plus ``1e-3`` times a scaled distance to the robot's own (prior) parameters, which fixes
  the combinations the data cannot see; the robot's own parameters are the starting point.

Columns of ``W`` are scaled to unit norm before solving (the condition number :attr:`Fit.cond` is
that of the scaled ``W``; :attr:`Fit.cond_raw` of ``W`` itself).
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from . import parameters as par
from . import consistent, feasible
from .base_parameters import base_parameters
from .feasible import typical
from .regressor import joint_frame_function, stacked
from .stream import samples_normal
from ..suggest import did_you_mean

METHODS = ("ls", "wls", "physical")
#: a base parameter whose scaled pivot is below this is not excited by the trajectory
EXCITATION_TOL = 1e-7
#: the physical fit's noise scale is at least this fraction of the (weighted) torques' RMS
FIT_FLOOR = 1e-6
#: an estimate's round-off: ROUNDOFF_FACTOR eps cond^2 |theta_scaled| (scaled by each column's norm)
ROUNDOFF_FACTOR = 10.0


@dataclass
class Fit:
    """The result of :func:`identify`.

    ``names``/``theta``/``std``: the base parameters, their estimates and standard deviations;
    ``rel_std``: ``100 std / |theta|`` (%); ``predicted``: ``(N, n)`` torques of the estimate;
    ``residual_rms``: per joint; ``cond``/``cond_raw``: of the stacked base regressor with unit-norm
    columns / as is; ``standard``: the standard parameters (``physical``; else ``None``).
    """
    method: str
    names: list
    theta: np.ndarray
    std: np.ndarray
    predicted: np.ndarray
    measured: np.ndarray
    t: np.ndarray
    cond: float
    cond_raw: float
    samples: int
    standard: np.ndarray | None = None
    standard_names: list = field(default_factory=list)
    iterations: int | None = None
    moves: list = field(default_factory=list)          # feasible.Move: what the projection changed
    nonphysical: list = field(default_factory=list)    # ls/wls: values outside the feasible set
    at_bound: set = field(default_factory=set)         # standard parameters at a bound
    base_bound: list = field(default_factory=list)     # per base parameter: "at", "beyond" or None
    roundoff: np.ndarray = field(default_factory=lambda: np.zeros(0))   # per base parameter
    roundoff_rel: float = 0.0
    rms: np.ndarray | None = None                      # residual RMS per joint from the normal equations

    @property
    def rel_std(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.abs(self.theta) > 0, 100.0 * self.std / np.abs(self.theta), np.inf)

    @property
    def residual_rms(self) -> np.ndarray:
        if self.predicted is None or self.measured is None:
            return self.rms                              # a streamed log: from the normal equations
        return np.sqrt(np.mean((self.predicted - self.measured) ** 2, axis=0))

    def as_dict(self) -> dict:
        out = {
            "method": self.method, "samples": self.samples, "cond": self.cond, "cond_raw": self.cond_raw,
            "residual_rms": self.residual_rms.tolist(),
            "base_parameters": [{"name": nm, "value": float(v), "std": float(s), "rel_std": _finite(r),
                                 "at_bound": bd == "at", "beyond_bound": bd == "beyond"}
                                for nm, v, s, r, bd in zip(self.names, self.theta, self.std, self.rel_std,
                                                           self.base_bound or [None] * len(self.names))],
        }
        if self.standard is not None:
            moved = {m.name: m for m in self.moves}
            out["standard_parameters"] = [
                {"name": nm, "value": float(v), "at_bound": nm in self.at_bound,
                 "projected_from": moved[nm].before if nm in moved else None}
                for nm, v in zip(self.standard_names, self.standard)]
            out["projection"] = [{"name": m.name, "before": m.before, "after": m.after, "moved": m.moved}
                                 for m in self.moves]
        if self.nonphysical:
            out["nonphysical"] = list(self.nonphysical)
        return out


def _finite(x):
    return float(x) if math.isfinite(x) else None


def needed_samples(b: int, n: int) -> int:
    """The fewest samples for ``b`` base parameters with ``n`` joints: more rows than unknowns."""
    return b // n + 1


def base_regressor_rows(robot, samples, B) -> np.ndarray:
    """``W`` (``N n x b``) of the base parameters ``B`` over ``samples``."""
    if B.independent == base_parameters(robot, numeric=True, exact=False).independent:
        f = "base_regressor"
        W = stacked(robot, samples.q, samples.qd, samples.qdd, quantity=f)
    else:
        W = stacked(robot, samples.q, samples.qd, samples.qdd, quantity=joint_frame_function(robot))[:, B.independent]
    return W


def identify(robot, samples, method="ls", friction=True, rotor=True, standard=False) -> Fit:
    """Estimate the base (``ls``, ``wls``) or physically consistent standard (``physical``) parameters
    of ``robot`` from ``samples`` (:class:`~symkin.identification.data.Samples`). ``standard=True``
    also computes the physically consistent standard parameters for ``ls``/``wls`` (``Fit.standard``;
    the reported base parameters stay the method's)."""
    if method not in METHODS:
        raise InputError(f"--method {method!r}: pick one of {', '.join(METHODS)}{did_you_mean(method, METHODS)}")
    if robot.free_parameters:
        names = ", ".join(map(str, robot.free_parameters))
        raise InputError(f"parameters {names} have no value; give them with --param NAME=VALUE")
    B = base_parameters(robot, numeric=True, friction=friction, rotor=rotor, exact=False)
    n, b = robot.n, B.count
    if samples.N < needed_samples(b, n):
        raise InputError(f"{samples.N} samples are too few for the {b} base parameters of {robot.name}: "
                         f"identification needs at least {needed_samples(b, n)} ({b} unknowns, {n} "
                         f"equations per sample), and many more to average the noise")
    W = base_regressor_rows(robot, samples, B)
    normal = samples_normal(robot, B, samples.q, samples.qd, samples.qdd, samples.tau)
    fit = solve(robot, B, normal, method, friction, rotor, standard, W=W,
                y=samples.tau.reshape(-1))
    fit.predicted = (W @ fit.theta).reshape(-1, n)
    fit.measured, fit.t = samples.tau, samples.t
    return fit


def solve(robot, B, normal, method="ls", friction=True, rotor=True, standard=False, W=None, y=None) -> Fit:
    """The estimate of :func:`identify` from the normal equations ``normal``
    (:class:`~symkin.identification.stream.Normal`: a whole log streamed, or one in-memory chunk);
    ``W``, ``y`` (the stacked base regressor and torques, when in memory) allow Householder QR when the
    Gram matrix is too ill-conditioned."""
    n, b = robot.n, B.count
    N = normal.samples
    if N < needed_samples(b, n):
        raise InputError(f"{N} samples are too few for the {b} base parameters of {robot.name}: "
                         f"identification needs at least {needed_samples(b, n)} ({b} unknowns, {n} "
                         f"equations per sample), and many more to average the noise")
    A = normal.gram()
    norms = np.sqrt(np.maximum(np.diag(A), 0.0))
    scale = np.where(norms > 0, norms, 1.0)
    ss = np.outer(scale, scale)
    Ws = None if W is None else W / scale
    ols = _QR.from_normal(A / ss, normal.Wty.sum(axis=0) / scale, float(normal.yty.sum()), N * n, Ws, y)
    dg = np.abs(np.diag(ols.R))            # in column order: a column not excited beyond the ones before
    missing = [k for k in range(b) if dg[k] <= EXCITATION_TOL * dg.max()]
    if missing:
        rank = b - len(missing)
        shown = ", ".join(B.names[k] for k in missing[:12]) + (", ..." if len(missing) > 12 else "")
        raise InputError(f"the trajectory does not excite the base parameter{'s' if len(missing) > 1 else ''} "
                         f"{shown} (rank {rank} of {b}): record a richer trajectory, e.g. from symkin excite")
    sv = np.linalg.svd(ols.R, compute_uv=False)                  # the singular values of Ws
    cond = float(sv[0] / sv[-1])
    sv_raw = np.linalg.svd(ols.R * scale, compute_uv=False)
    cond_raw = float(sv_raw[0] / sv_raw[-1]) if sv_raw[-1] > 0 else math.inf
    theta, cov = ols.solve(scale)
    theta_ls, cov_ls, g = theta, cov, None
    if method in ("wls", "physical") or standard:
        dof = max(N - b / n, 1.0)
        sig = np.sqrt(normal.residual2(theta) / dof)
        sig = np.where(sig > 0, sig, max(sig.max(), 1e-12))
        g = 1.0 / sig
        g2 = g ** 2
        yty_w = float(g2 @ normal.yty)
        wqr = _QR.from_normal(normal.gram(g2) / ss, (g2 @ normal.Wty) / scale, yty_w,
                              N * n, None if W is None else Ws * np.tile(g, N)[:, None],
                              None if W is None else y * np.tile(g, N))
        theta, cov = wqr.solve(scale)
        if method == "ls":
            theta_w, theta, cov = theta, theta_ls, cov_ls
    fit = Fit(method, list(B.names), theta, np.sqrt(np.maximum(np.diag(cov), 0)), None,
              None, None, cond, cond_raw, N)
    # the solver's round-off: normal equations lose cond^2 (the Gram matrix), |dz| <~ eps cond^2 |z|
    fit.roundoff_rel = ROUNDOFF_FACTOR * np.finfo(float).eps * cond ** 2
    fit.roundoff = fit.roundoff_rel * np.linalg.norm(theta * scale) / scale
    if method == "physical" or standard:
        # the wls criterion in the base parameters, in units of its residual variance (at least
        # FIT_FLOOR of the weighted torques' RMS: noise-free data has no residual to scale by)
        floor = (FIT_FLOOR ** 2) * yty_w / max(wqr.rows, 1)
        Rs = wqr.R * scale / math.sqrt(max(wqr.res2 / max(wqr.rows - b, 1), floor, 1e-300))
        pi, iters = physical(robot, B, Rs, theta_w if method == "ls" else theta, friction, rotor)
        fit.standard_names, fit.iterations = list(par.layout(robot).names), iters
        settle(fit, robot, B, pi, friction, rotor)
    fit.base_bound = base_bounds(robot, B, fit)
    fit.rms = np.sqrt(normal.residual2(fit.theta) / max(N, 1))
    return fit


def settle(fit, robot, B, pi, friction=True, rotor=True):
    """The standard parameters of ``fit`` from the physical solution ``pi`` (see
    :mod:`~symkin.identification.feasible`): ``physical`` -- ``pi`` projected onto the feasible set
    (its base parameters those of the projection); ``ls``/``wls`` -- the completion of the method's own
    estimates next to ``pi``, projected when it is outside the set by round-off only, else
    ``fit.standard = None`` and ``fit.nonphysical`` names the values (``--out`` refuses): the drive values
    below 0 that are a base parameter alone, then -- searched with ``K pi = theta`` as an equality
    (:func:`~.consistent.minimise_exact`, whose phase I proves that none exists) -- the base parameters of
    the bodies that the exact model of least violation leaves non-physical."""
    if fit.method == "physical":
        fit.standard, fit.moves = feasible.project(robot, pi)
        fit.theta = B.K_numeric @ fit.standard
    else:
        s = feasible.tolerance_scale(robot)
        alone = feasible.base_alone(robot, B)
        bad = [r for r, c in alone.items() if fit.theta[r] < -max(feasible.ROUNDOFF * s[c], fit.roundoff[r])]
        fit.nonphysical = [f"{B.names[r]} = {fit.theta[r]:.4g}" for r in bad]
        theta = fit.theta.copy()
        theta[bad] = 0.0                             # the rest is judged without the ones named already
        pc = feasible.completion(robot, B, pi, theta)
        tol = max(feasible.ROUNDOFF, fit.roundoff_rel)
        blocking = None
        if feasible.bad_bodies(robot, pc, tol) or _drive_values(robot, pc, tol)[0]:   # search another completion
            pe, res = physical(robot, B, None, theta, friction, rotor, start=pi, exact=True)
            pc = feasible.completion(robot, B, feasible.project(robot, pe)[0], theta)
            if not res.feasible:
                pc, blocking = pe, res.share
        if blocking is None:                         # no proof at hand: judge the completion itself
            fit.nonphysical += [f"{nm} = {v:.4g}" for nm, v in zip(*_drive_values(robot, pc, tol))]
            broken = feasible.bad_bodies(robot, pc, tol)
            drives = []
        else:                                        # the bodies and drive values the proof rests on
            nb = len(par.layout(robot).body)
            broken = [i for i in range(nb) if blocking[i] >= SHARE]
            drives = [int(c) for c, sh in zip(res.bounded, blocking[nb:]) if sh >= SHARE]
        if broken or drives:
            lay = par.layout(robot)
            cols = [c for i in broken for c in lay.body[i]] + drives
            rows = [r for r in range(B.count) if np.any(B.K_numeric[r, cols] != 0)]
            touched = [sum(bool(np.any(B.K_numeric[r, list(b)] != 0)) for b in lay.body) for r in rows]
            rows = [r for _, r in sorted(zip(touched, rows))]     # the named bodies' own ones first
            shown = ", ".join(f"{B.names[r]} = {fit.theta[r]:.4g}" for r in rows[:6]) + (", ..." if len(rows) > 6 else "")
            what = [f"bod{'ies' if len(broken) > 1 else 'y'} {', '.join(robot.joints[i].name for i in broken)}"] if broken else []
            what += [f"{lay.names[c]} >= 0" for c in drives]
            if blocking is not None:                 # phase I's Farkas certificate: none exists
                # first: the one line shows six items, and the drive values below 0 can fill it
                fit.nonphysical.insert(0, f"no physical model has {shown} (they conflict with {' and '.join(what)})")
            else:
                fit.nonphysical.append(f"the nearest model with {shown} found breaks {what[0]}")
        if fit.nonphysical:
            fit.standard, fit.moves = None, []
        else:
            fit.standard, fit.moves = feasible.project(robot, pc)
    if fit.standard is not None:
        fit.at_bound = feasible.at_bound(robot, fit.standard)


def _drive_values(robot, pi, tol=feasible.ROUNDOFF):
    """The names and values of the drive parameters of ``pi`` below their bound beyond round-off."""
    lay, s = par.layout(robot), feasible.tolerance_scale(robot)
    bad = [c for c in feasible.drive_bounded(robot) if pi[c] < -tol * s[c]]
    return [lay.names[c] for c in bad], [pi[c] for c in bad]


def base_bounds(robot, B, fit) -> list:
    """Per base parameter: ``"at"`` (at its bound), ``"beyond"`` (an unconstrained estimate below it) or
    ``None``; only the base parameters that are one ``Ia``/``fv``/``fc`` alone have a bound of their own."""
    s = feasible.tolerance_scale(robot)
    out = [None] * len(fit.theta)
    for r, c in feasible.base_alone(robot, B).items():
        v = fit.theta[r]
        if v < -max(feasible.ROUNDOFF * s[c], fit.roundoff[r] if len(fit.roundoff) else 0.0):
            out[r] = "beyond"
        elif v <= feasible.AT_BOUND * s[c]:
            out[r] = "at"
    return out


class _QR:
    """``R`` of the QR of ``[Ws y]`` (``Ws`` the column-scaled regressor; ``Q`` is never formed), and
    least squares with it: ``R theta = Q^T y``, residual ``|r| = |R_{b+1,b+1}|``.

    ``R`` is the Cholesky factor of the Gram matrix ``Ws^T Ws`` (one matrix product: ten
    times faster than Householder QR on tall data) while ``Ws`` is well conditioned (its diagonal
    within ``1e-6`` of the largest: squaring loses at most twelve of sixteen digits, far below the
    estimates' standard deviations); otherwise Householder QR."""

    @classmethod
    def from_normal(cls, A, c, yy, rows, Ws=None, y=None):
        """From ``A = Ws^T Ws``, ``c = Ws^T y``, ``yy = y^T y`` (``rows`` of them); ``Ws``, ``y`` when
        at hand for Householder QR if ``A`` is too ill-conditioned, else an error."""
        self = cls.__new__(cls)
        b = A.shape[0]
        self.rows = rows
        R = None
        try:
            R = np.linalg.cholesky(A).T
            d = np.abs(np.diag(R))
            if not np.all(np.isfinite(R)) or d.min() < 1e-6 * d.max():
                R = None
        except np.linalg.LinAlgError:
            pass
        if R is not None:
            self.R = R
            self.qy = np.linalg.solve(R.T, c)
            self.res2 = max(float(yy - self.qy @ self.qy), 0.0)
            return self
        if Ws is None:
            raise InputError("the log's base regressor is too ill-conditioned for the normal equations that a "
                             "streamed log is reduced to (some base parameters are barely excited): record a "
                             "richer trajectory, e.g. from symkin excite, or identify one file that fits in memory")
        Ra = np.linalg.qr(np.column_stack([Ws, y]), mode="r")
        self.R, self.qy = Ra[:b, :b], Ra[:b, b]
        self.res2 = float(Ra[b, b]) ** 2 if Ra.shape[0] > b else 0.0
        return self

    def solve(self, scale):
        """``theta`` (unscaled) and its covariance ``s^2 (W^T W)^-1``, ``s^2`` the residual variance."""
        b = self.R.shape[0]
        Rinv = np.linalg.solve(self.R, np.eye(b))
        z = Rinv @ self.qy
        s2 = self.res2 / max(self.rows - b, 1)
        cov = s2 * (Rinv @ Rinv.T)
        return z / scale, cov / np.outer(scale, scale)


# ----------------------------------------------------------------------------
# physically consistent


#: the prior's weight against the fit (the fit in units of the noise variance)
PRIOR_WEIGHT = 1e-3


#: a body or drive value that carries at least this share of the proof that no exact model is physical
#: is named in the refusal
SHARE = 0.01


def physical(robot, B, Rs, theta, friction=True, rotor=True, start=None, exact=False):
    """``(pi, steps)``: the physically consistent standard parameters (see the module docstring) and
    the Newton steps of the barrier method (:mod:`~symkin.identification.consistent`).

    Minimises ``|Rs (K pi - theta)|^2 + prior`` (``Rs^T Rs = W^T G^2 W / s^2``: a deviation of one
    standard deviation costs one) over the standard parameters with every body's pseudo-inertia
    positive definite and the drive parameters ``Ia, fv, fc >= 0``, from the robot's own parameters
    (each ``J`` nudged positive definite) or from ``start``. ``exact=True``: the prior with
    ``K pi = theta`` as an equality constraint (a physical model with exactly these base parameters, if
    there is one; if there is none, the exact model of least violation), and ``(pi, result)``
    instead, ``result`` the :class:`~.consistent.ExactResult` (its proof that none exists, what blocks;
    its ``bounded`` the standard columns)."""
    lay = par.layout(robot)
    pi0 = par.numeric_values(robot)
    ps = pi0 if start is None else np.asarray(start, float)
    K, b, P = B.K_numeric, B.count, lay.size
    s = typical(robot)
    free = [c for cols in lay.body for c in cols]
    bounded = []
    for cols in lay.drive:
        for m, c in enumerate(cols or ()):
            if (m == 0 and rotor) or (m > 0 and friction):
                free.append(c)
                if m < 3:
                    bounded.append(c)
    E = np.zeros((P, len(free)))
    E[free, np.arange(len(free))] = 1.0
    fixed = pi0.copy()
    fixed[free] = 0.0
    w = math.sqrt(PRIOR_WEIGHT * b / P)
    theta = np.asarray(theta, float)
    where = {c: k for k, c in enumerate(free)}
    x0 = ps[free].copy()
    if exact:
        body_idx = [[where[c] for c in cols] for cols in lay.body]
        res = consistent.minimise_exact(body_idx, [where[c] for c in bounded], K @ E, theta - K @ fixed,
                                        s[free], pi0[free], x0)
        return fixed + E @ res.x, dataclasses.replace(res, bounded=np.array(free)[res.bounded])
    RK = Rs @ K
    M = np.vstack([RK @ E, w * E / s[:, None]])
    v = np.concatenate([Rs @ theta - RK @ fixed, w * (pi0 - fixed) / s])
    for cols in lay.body:
        J0 = par.pseudo_inertia(ps[list(cols)])
        J0 = J0 + max(1e-8, -np.linalg.eigvalsh(J0)[0] + 1e-6 * max(np.trace(J0), 1e-6)) * np.eye(4)
        x0[[where[c] for c in cols]] = par.from_pseudo_inertia(J0)
    for c in bounded:
        x0[where[c]] = max(x0[where[c]], 1e-6 * s[c])
    problem = consistent.Problem([[where[c] for c in cols] for cols in lay.body], [where[c] for c in bounded],
                                 M, v, s[free])
    res = consistent.minimise(problem, x0)
    if not res.converged:
        warnings.warn(f"the physical fit of {robot.name} stopped after {res.steps} Newton steps with a duality gap "
                      f"of {res.gap:.2g} (wanted {consistent.GAP:g} of the objective {res.f:.4g}): its estimates are "
                      f"physical but may be slightly off the best fit", RuntimeWarning, stacklevel=2)
    return fixed + E @ res.x, res.steps
