"""``symkin.assemble(robot, q_independent, seed=None)``: the dependent joints of a closed mechanism from
its independent ones (the forward kinematics of a parallel robot), by Newton's method on ``phi(q) = 0``.

Each step solves ``Phi_d dq_d = -phi`` (``Phi_d``: the columns of the dependent coordinates), halving
the step while ``|phi|`` does not decrease. The branch (elbow up or down, the four-bar's open or
crossed form) is the one Newton reaches from ``seed``: a full joint vector (its independent entries are
replaced by ``q_independent``) or the dependent entries alone; default zeros. Converged when
``|phi|_inf <= tol`` (1e-12, metres and radians); otherwise :class:`AssemblyError` with the residual.
Without a seed, zeros are tried first, then seeded random dependent values (a mechanism is often
singular at q = 0: the four-bar stretched out). Revolute dependent joints come back in (-pi, pi] where
that stays within their limits.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .coordinates import independent_coordinates
from .model import row_names


class AssemblyError(InputError):
    """The loops cannot be closed from these independent coordinates (the residual says how far)."""

    def __init__(self, message, q, residual, iterations):
        super().__init__(message)
        self.q, self.residual, self.iterations = q, residual, iterations


@dataclass
class Assembly:
    q: np.ndarray
    residual: float
    iterations: int
    independent: list
    dependent: list


def assemble(robot, q_independent, seed=None, tol: float = 1e-12, max_iterations: int = 50, full=False):
    """The full joint vector ``q`` with ``phi(q) = 0`` and the independent coordinates given (see the
    module docstring); ``full=True`` returns an :class:`Assembly` (q, residual, iterations)."""
    if not robot.constraints:
        raise InputError(f"{robot.name} has no constraints: every joint is independent, nothing to assemble")
    ind, dep = independent_coordinates(robot)
    names = robot.joint_names
    qi = np.asarray(q_independent, dtype=float).reshape(-1)
    if qi.shape[0] != len(ind):
        raise InputError(f"{len(qi)} independent values given; {robot.name} has {len(ind)} independent "
                         f"coordinates ({', '.join(names[k] for k in ind)})")
    if not np.all(np.isfinite(qi)):
        raise InputError("the independent coordinates must be finite numbers")
    q = np.zeros(robot.n)
    if seed is not None:
        s = np.asarray(seed, dtype=float).reshape(-1)
        if s.shape[0] == robot.n:
            q[:] = s
        elif s.shape[0] == len(dep):
            q[dep] = s
        else:
            raise InputError(f"the seed has {s.shape[0]} values; give {robot.n} (every joint) or {len(dep)} "
                             f"(the dependent ones: {', '.join(names[k] for k in dep)})")
        if not np.all(np.isfinite(q)):
            raise InputError("the seed must be finite numbers")
    q[ind] = qi
    phi_f, jac_f = robot.numeric("constraint"), robot.numeric("constraint_jacobian")
    starts = [q]
    if seed is None:                     # zeros, then seeded random starts (a singular zero pose)
        rng = np.random.default_rng(0)
        for _ in range(RANDOM_STARTS):
            s = q.copy()
            s[dep] = rng.uniform(-np.pi, np.pi, len(dep))
            starts.append(s)
    best = None
    for q0 in starts:
        got = _newton(phi_f, jac_f, q0, dep, tol, max_iterations)
        if best is None or got[1] < best[1]:
            best = got
        if got[1] <= tol:
            break
    q, err, it, r = best
    q = _wrapped(robot, q, dep)
    if not err <= tol:
        worst = int(np.argmax(np.abs(r)))
        raise AssemblyError(f"cannot close the loops of {robot.name} at "
                            f"{', '.join(f'{names[k]} = {q[k]:.6g}' for k in ind)}: Newton stopped after {it} "
                            f"iterations with residual {err:.3g} (row {row_names(robot.constraints)[worst]}); "
                            f"unreachable, or try another --seed", q, err, it)
    if full:
        return Assembly(q, err, it, ind, dep)
    return q


RANDOM_STARTS = 8


def _wrapped(robot, q, dep):
    """Revolute dependent joints brought into (-pi, pi] where that keeps them within their limits."""
    q = q.copy()
    coords = robot.coordinates
    for k in dep:
        j = coords[k]
        if j.type.value != "revolute":
            continue
        w = float(np.arctan2(np.sin(q[k]), np.cos(q[k])))
        lo = -np.inf if j.lower is None else float(j.lower)
        hi = np.inf if j.upper is None else float(j.upper)
        if lo <= w <= hi:
            q[k] = w
    return q


def _newton(phi_f, jac_f, q, dep, tol, max_iterations):
    """``(q, |phi|_inf, iterations, phi)`` of Newton's method from ``q`` (dependent entries moved)."""
    r = np.atleast_1d(phi_f(q))
    err = float(np.linalg.norm(r))
    it = 0
    while float(np.max(np.abs(r))) > tol and it < max_iterations:
        it += 1
        Pd = np.atleast_2d(jac_f(q))[:, dep]
        trial, rt, et = _step(phi_f, q, dep, r, err, np.linalg.lstsq(Pd, -r, rcond=None)[0])
        if et >= err:            # Newton's step does not help (a singular Phi_d): Levenberg-Marquardt steps
            A, g = Pd.T @ Pd, Pd.T @ r
            mu = 1e-6 * max(1.0, float(np.trace(A)))
            while et >= err and mu < 1e8:
                trial, rt, et = _step(phi_f, q, dep, r, err, -np.linalg.solve(A + mu * np.eye(len(dep)), g),
                                      halve=False)
                mu *= 10
        if et >= err:
            break
        q, r, err = trial, rt, et
    return q, float(np.max(np.abs(r))), it, r


def _step(phi_f, q, dep, r, err, step, halve=True):
    """The step (halved while ``|phi|`` does not decrease, with ``halve``): ``(q, phi, |phi|_inf)``."""
    t = 1.0
    while True:
        trial = q.copy()
        trial[dep] += t * step
        rt = np.atleast_1d(phi_f(trial))
        et = float(np.linalg.norm(rt))
        if et < err or not halve or t < 1e-4:
            return trial, rt, et
        t /= 2
