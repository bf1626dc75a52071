"""``symkin.assemble(robot, q_independent, seed=None)``: the dependent joints of a closed mechanism from
its independent ones (the forward kinematics of a parallel robot), by Newton's method on ``phi(q) = 0``.

Each step solves ``Phi_d dq_d = -phi`` (``Phi_d``: the columns of the dependent coordinates), halving
the step while ``|phi|`` does not decrease. The branch (elbow up or down, the four-bar's open or
crossed form) is the one Newton reaches from ``seed``: a full joint vector (its independent entries are
replaced by ``q_independent``) or the dependent entries alone; default zeros. Converged when
``|phi|_inf <= tol`` (1e-12, metres and radians); otherwise :class:`AssemblyError` with the residual.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .coordinates import independent_coordinates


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
    r = np.atleast_1d(phi_f(q))
    err = float(np.max(np.abs(r)))
    it = 0
    while err > tol and it < max_iterations:
        it += 1
        Pd = np.atleast_2d(jac_f(q))[:, dep]
        step = np.linalg.lstsq(Pd, -r, rcond=None)[0]
        t = 1.0
        while True:
            trial = q.copy()
            trial[dep] += t * step
            rt = np.atleast_1d(phi_f(trial))
            et = float(np.max(np.abs(rt)))
            if et < err or t < 1e-4:
                break
            t /= 2
        if et >= err and t < 1e-4:
            break
        q, r, err = trial, rt, et
    if not err <= tol:
        worst = int(np.argmax(np.abs(r)))
        from .model import row_names
        raise AssemblyError(f"cannot close the loops of {robot.name} at "
                            f"{', '.join(f'{names[k]} = {q[k]:.6g}' for k in ind)}: Newton stopped after {it} "
                            f"iterations with residual {err:.3g} (row {row_names(robot.constraints)[worst]}); "
                            f"unreachable, or try another --seed", q, err, it)
    if full:
        return Assembly(q, err, it, ind, dep)
    return q
