"""The physically feasible set of the standard parameters, and what ``identify --out`` writes.

The feasible set (what :func:`symkin.load` accepts, with a margin so that a written model keeps
loading after its values are rounded to 12 significant digits):

* each body's pseudo-inertia ``J = [[Sigma, h], [h^T, m]]`` (:func:`~.parameters.pseudo_inertia`)
  positive definite with every eigenvalue at least :data:`MARGIN` times its trace -- hence a positive
  mass and an inertia about the centre of mass that is positive definite (its eigenvalues are sums of
  two eigenvalues of ``J``'s Schur complement, each at least ``MARGIN tr J``);
* each drive's ``Ia, fv, fc >= 0`` (zero is physical); ``off`` is free.

:func:`project` moves a parameter vector onto that set (drive values clipped at 0, each ``J``'s
eigenvalues raised to the floor) and says how far each value moved. :func:`violations` names the
values that are outside the set by more than :data:`ROUNDOFF` (relative: the parameter's typical size,
at least 1 in SI units, for a drive value; ``tr J`` for a body): the ``ls``/``wls`` estimates, which no constraint bounds, are
refused then rather than clipped. :func:`at_bound` names the parameters on the set's boundary.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import parameters as par

#: every eigenvalue of a body's pseudo-inertia is at least MARGIN * trace(J) in what is written
MARGIN = 1e-9
#: an estimate outside the feasible set by less than this (relative) is round-off, and is projected
ROUNDOFF = 1e-8
#: a value within this (relative) of its bound is reported as at the bound
AT_BOUND = 1e-6


@dataclass(frozen=True)
class Move:
    """One standard parameter the projection changed: ``name``, ``before``, ``after``."""
    name: str
    before: float
    after: float

    @property
    def moved(self) -> float:
        return abs(self.after - self.before)


def drive_bounded(robot) -> list:
    """The column indices with a lower bound 0: every drive's ``Ia``, ``fv``, ``fc``."""
    return [c for cols in par.layout(robot).drive if cols is not None for c in cols[:3]]


def tolerance_scale(robot) -> np.ndarray:
    """The scale of :data:`ROUNDOFF` and :data:`AT_BOUND` for each drive value: its typical size, at least
    1 (SI units): a rotor inertia of -2e-11 kg m^2 is round-off whatever the rotor."""
    return np.maximum(typical(robot), 1.0)


def typical(robot) -> np.ndarray:
    """A typical size of every standard parameter (the scale of the tolerances and of the physical fit's
    prior): the robot's own value, or 0.1 kg, 0.01 kg m, ... where it is 0."""
    lay = par.layout(robot)
    pi0 = par.numeric_values(robot)
    s = np.empty(lay.size)
    mass = max([abs(pi0[c[0]]) for c in lay.body] + [0.1])
    for cols in lay.body:
        m = max(abs(pi0[cols[0]]), 0.1 * mass)
        s[cols[0]] = m
        s[cols[1]:cols[3] + 1] = m * 0.1
        s[cols[4]:cols[9] + 1] = m * 0.01
    for cols in lay.drive:
        if not cols:
            continue
        s[cols[0]] = 1e-3
        s[cols[1]:cols[3] + 1] = 0.1
    return np.maximum(np.abs(pi0), s)


def _eig(pi, cols):
    J = par.pseudo_inertia(pi[list(cols)])
    return np.linalg.eigh((J + J.T) / 2)


def project(robot, pi) -> tuple:
    """``(pi_feasible, moves)``: ``pi`` moved onto the feasible set (see the module docstring) and the
    list of :class:`Move` for every value that changed."""
    lay = par.layout(robot)
    out = np.array(pi, float)
    for c in drive_bounded(robot):
        out[c] = max(out[c], 0.0)
    for cols in lay.body:
        w, V = _eig(out, cols)
        floor = MARGIN * max(float(np.sum(np.maximum(w, 0))), 1e-300)
        if w[0] < floor:
            J = (V * np.maximum(w, floor)) @ V.T
            out[list(cols)] = par.from_pseudo_inertia((J + J.T) / 2)
    moves = [Move(lay.names[k], float(pi[k]), float(out[k])) for k in range(lay.size) if out[k] != pi[k]]
    return out, moves


def violations(robot, pi, tol=ROUNDOFF) -> list:
    """The values of ``pi`` outside the feasible set by more than ``tol`` (relative), as text:
    ``"fv_3 = -0.0012"``, ``"body q6 (m_6..Izz_6): pseudo-inertia eigenvalue -3e-05"``."""
    lay = par.layout(robot)
    s = tolerance_scale(robot)
    bad = [f"{lay.names[c]} = {pi[c]:.4g}" for c in drive_bounded(robot) if pi[c] < -tol * s[c]]
    for i in bad_bodies(robot, pi, tol):
        cols = lay.body[i]
        bad.append(f"body {robot.joints[i].name} ({lay.names[cols[0]]}..{lay.names[cols[-1]]}): its pseudo-inertia "
                   f"has eigenvalue {_eig(pi, cols)[0][0]:.3g}")
    return bad


def bad_bodies(robot, pi, tol=ROUNDOFF) -> list:
    """The indices of the bodies whose pseudo-inertia has an eigenvalue below ``-tol tr J``."""
    out = []
    for i, cols in enumerate(par.layout(robot).body):
        w, _ = _eig(pi, cols)
        if w[0] < -tol * max(float(np.sum(np.abs(w))), 1e-300):
            out.append(i)
    return out


def at_bound(robot, pi, tol=AT_BOUND) -> set:
    """The names of the standard parameters of ``pi`` at (or, unconstrained, beyond) a bound: a drive's
    ``Ia``/``fv``/``fc`` within ``tol`` of its typical size above 0 or below 0; every parameter of a body
    whose pseudo-inertia has an eigenvalue within ``tol`` of its trace above 0 (or below)."""
    lay = par.layout(robot)
    s = tolerance_scale(robot)
    out = {lay.names[c] for c in drive_bounded(robot) if pi[c] <= tol * s[c]}
    for cols in lay.body:
        w, _ = _eig(pi, cols)
        if w[0] <= tol * max(float(np.sum(np.abs(w))), 1e-300):
            out.update(lay.names[c] for c in cols)
    return out


def base_alone(robot, B) -> dict:
    """``{base index: standard column}`` for the base parameters that are one bounded drive parameter
    alone (``FV3 = fv_3``): their own estimate has the bound."""
    bounded = set(drive_bounded(robot))
    out = {}
    for r, row in enumerate(B.K_numeric):
        nz = np.flatnonzero(row)
        if len(nz) == 1 and nz[0] in bounded and row[nz[0]] == 1:
            out[r] = int(nz[0])
    return out


def completion(robot, B, pi_near, theta) -> np.ndarray:
    """Standard parameters whose base parameters are exactly ``theta``: ``pi_near`` changed as little as
    possible (each parameter in units of its typical size) -- ``pi_near`` a physical fit near
    ``theta``, so that a physical ``theta`` gets a physical completion."""
    s = typical(robot)
    K = B.K_numeric
    r = np.asarray(theta, float) - K @ pi_near
    z, *_ = np.linalg.lstsq(K * s, r, rcond=None)
    return pi_near + s * z


def refusal(fit) -> str:
    """The one-line reason ``identify --out`` writes nothing for an ``ls``/``wls`` ``fit`` whose estimates
    are not physically consistent (``fit.nonphysical``)."""
    shown = "; ".join(fit.nonphysical[:6]) + ("; ..." if len(fit.nonphysical) > 6 else "")
    return (f"--out: the {fit.method} estimates are not physically consistent ({shown}): no model with them "
            f"loads; identify with --method physical for a model that does")
