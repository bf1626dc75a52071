"""The textbook IK iterations, for teaching: ``newton`` (inverse Jacobian, square only), ``pinv``
(pseudo-inverse), ``transpose`` (Jacobian transpose with Buss's step length), ``dls`` (damped least
squares, fixed damping) -- plain Python loops over the CasADi FK and Jacobian."""
from __future__ import annotations

import numpy as np

from .. import lie
from ..engines import NUMPY
from .problem import IKMethod, _attempt_seeds, _Best


def run_textbook(prob, method, max_attempts, max_iterations, damping):
    robot = prob.robot
    fk = robot.function("fk")
    mask = prob.mask
    jac = robot.function("jacobian", frame="base" if prob.position_only or mask else "body")
    rows = [i for i in range(6) if mask[i]] if mask else None
    iters = int(max_iterations or (2000 if method is IKMethod.TRANSPOSE else 100))
    lam = 0.01 if damping is None else float(damping)
    if method is IKMethod.NEWTON:
        m = 3 if prob.position_only else (len(rows) if mask else 6)
        if robot.n != m:
            raise ValueError(f"newton uses the inverse Jacobian, which needs a square {m}x{m} Jacobian; "
                             f"{robot.name} has {robot.n} joints (use method 'pinv' or 'dls')")
    best = _Best(prob.q0, prob.errors(prob.q0), prob.position_only)
    for x0 in _attempt_seeds(prob, max_attempts):
        x = np.array(x0, dtype=float)
        for _ in range(iters):
            Tq = np.array(fk(x), dtype=float)
            J = np.array(jac(x), dtype=float)
            if mask:                   # world-frame task error, the base Jacobian's rows
                w = np.asarray(lie.log_so3(prob.T[0:3, 0:3] @ Tq[0:3, 0:3].T, NUMPY), float).reshape(-1)
                e, J = np.concatenate([prob.T[0:3, 3] - Tq[0:3, 3], w])[rows], J[rows, :]
            elif prob.position_only:
                e, J = prob.T[0:3, 3] - Tq[0:3, 3], J[0:3, :]
            else:
                e = lie.log_se3(lie.se3_inverse(Tq, NUMPY) @ prob.T).reshape(-1)
            err = prob.errors(x)
            best.offer(x, err)
            if prob.ok(err):
                return best
            prob.iterations += 1
            dq = _textbook_step(method, J, e, lam)
            if dq is None:          # singular Jacobian (newton): this attempt is over
                break
            x = np.clip(x + dq, prob.lower, prob.upper)
            if prob.time_left() <= 0:
                break
    return best


def _textbook_step(method, J, e, lam):
    if method is IKMethod.NEWTON:              # J dq = e
        if np.linalg.cond(J) > 1e12:
            return None
        return np.linalg.solve(J, e)
    if method is IKMethod.PINV:                # dq = J^+ e
        return np.linalg.pinv(J, rcond=1e-10) @ e
    if method is IKMethod.TRANSPOSE:           # dq = alpha J^T e, alpha = <e, JJ^T e> / |JJ^T e|^2 (Buss)
        g = J.T @ e
        Jg = J @ g
        den = float(Jg @ Jg)
        return g * (float(e @ Jg) / den if den > 0 else 0.0)
    # DLS: dq = J^T (J J^T + lambda^2 I)^-1 e
    return J.T @ np.linalg.solve(J @ J.T + lam * lam * np.eye(J.shape[0]), e)
