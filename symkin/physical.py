"""Physical consistency of a model once its parameters have values -- one check for every loader.

A spec may give a mass, an inertia, a friction coefficient or a base pose through parameters
(``mass: m1`` with ``m1: -2``); literal numbers are checked where they are read, values that
come from parameters only here, after substitution. :func:`check_physical` runs at the end of
every loader and in :meth:`symkin.robot.Robot.with_parameters` (so ``--param`` too). Quantities
that still hold a parameter without a value are checked when it gets one.

The rules (``SpecError`` naming the joint and the parameter values used):

* every constant (DH/URDF transforms, axes, ``base``, ``tool``, gravity, mass properties, motor and
  friction data) is a finite real number -- no ``inf`` from ``1e400``-like values, no NaN;
* mass >= 0; the inertia about the COM symmetric and positive semi-definite relative to its scale
  (smallest eigenvalue >= -1e-6 times the largest, minus 1e-15 kg m²: ``ixx = -9e-10, iyy = izz = 1e-9``
  is refused);
* motor inertia >= 0; gear ratio non-zero (its sign, the motor's direction as in the Robotics
  Toolbox's ``G``, does not enter the dynamics, which use ``r^2 J_m``); viscous and Coulomb friction >= 0;
* ``base`` and ``tool`` rigid transforms: ``R R^T = I`` and ``det R = +1`` (to 1e-6), last row ``[0 0 0 1]``;
* joint axes not zero (a zero axis given through a parameter turns into 0/0 when normalised).
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from .errors import SpecError

#: tolerance of the rotation test of base and tool (as for a literal ``matrix:``)
ROTATION_TOL = 1e-6
#: positive semi-definite inertia: the smallest eigenvalue may be below 0 by this fraction of the largest
#: (a file's 6-digit rounding), plus :data:`PSD_ATOL` kg m² (inertias that are zero up to rounding noise,
#: as the 1e-20 of some iCub links; far below any body's inertia: a 1 mg, 1 mm bead has 4e-13)
PSD_RTOL = 1e-6
PSD_ATOL = 1e-15


def _values_used(expr, values) -> str:
    used = sorted((s for s in getattr(expr, "free_symbols", ()) if values.get(s) is not None), key=str)
    return (" with " + ", ".join(f"{s} = {values[s]:g}" for s in used)) if used else ""


def numeric_value(expr, values):
    """``expr`` with ``values`` substituted as a float, ``None`` while a symbol has no value, or NaN
    when it is not a finite real number."""
    if isinstance(expr, (int, float)) and not isinstance(expr, bool):
        return float(expr) if math.isfinite(expr) else math.nan
    e = expr
    if e.is_Number:
        try:
            x = float(e)
        except (OverflowError, TypeError, ValueError):
            return math.nan
        return x if math.isfinite(x) else math.nan
    if e.free_symbols:
        e = e.xreplace({s: sp.Float(v) for s, v in values.items() if v is not None and s in e.free_symbols})
        if e.free_symbols:
            return None
    if e.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        return math.nan
    try:
        z = complex(e)
    except (TypeError, ValueError, OverflowError):
        return math.nan
    if z.imag != 0 and abs(z.imag) > 1e-12 * max(1.0, abs(z.real)):
        return math.nan
    return z.real if math.isfinite(z.real) else math.nan


def _matrix_values(M, values):
    """Float array of ``M`` (NaN for non-finite entries), or ``None`` when an entry is still symbolic."""
    out = np.empty(M.shape)
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            v = numeric_value(M[i, j], values)
            if v is None:
                return None
            out[i, j] = v
    return out


def _finite(expr, what, values):
    v = numeric_value(expr, values)
    if v is not None and not math.isfinite(v):
        shown = expr
        if getattr(expr, "free_symbols", None):
            shown = expr.xreplace({s: sp.Float(x) for s, x in values.items() if x is not None})
        raise SpecError(f"{what}: {expr} is {shown}{_values_used(expr, values)}, not a real finite number")
    return v


def _finite_matrix(M, what: str, values):
    """``M`` (SymPy) as floats with ``values`` substituted, or None while an entry stays symbolic;
    SpecError when an entry is not finite."""
    A = _matrix_values(M, values)
    if A is not None and not np.all(np.isfinite(A)):
        raise SpecError(f"{what}: an entry is not a finite real number{_values_used(M, values)}")
    return A


def check_rigid(T, what: str, values=None):
    """A numeric 4x4 (SymPy) must be a rigid transform; symbolic entries without values pass."""
    values = values or {}
    A = _finite_matrix(T, what, values)
    if A is None:
        return
    R = A[:3, :3]
    if np.abs(A[3] - [0, 0, 0, 1]).max() > 0 or np.abs(R @ R.T - np.eye(3)).max() > ROTATION_TOL \
            or abs(np.linalg.det(R) - 1) > ROTATION_TOL:
        raise SpecError(f"{what}: not a rigid transform (R Rᵀ = I, det R = 1 and a last row [0, 0, 0, 1] "
                        f"are needed){_values_used(T, values)}")


def check_inertia_values(I, what: str, values=None):
    """A 3x3 inertia about the COM: finite, symmetric, positive semi-definite (symbolic entries pass)."""
    values = values or {}
    A = _finite_matrix(I, what, values)
    if A is None:
        return
    scale = max(1.0, float(np.abs(A).max()))
    B = A / scale                               # eigenvalues of entries near 1e308 would overflow
    if np.abs(B - B.T).max() > 1e-12:
        raise SpecError(f"{what}: the inertia matrix is not symmetric{_values_used(I, values)}")
    ev = np.linalg.eigvalsh((B + B.T) / 2)
    if ev[0] < -(PSD_RTOL * max(abs(ev[0]), abs(ev[-1])) + PSD_ATOL / scale):
        raise SpecError(f"{what}: the inertia matrix is not positive semi-definite (eigenvalues "
                        f"{', '.join(f'{x * scale:.6g}' for x in ev)}){_values_used(I, values)}")


def _at_least(expr, bound, what, values):
    v = _finite(expr, what, values)
    if v is None:
        return
    if v < bound:
        raise SpecError(f"{what} must not be negative, got {v:g}{_values_used(expr, values)}")


def check_physical(robot, changed=None):
    """Raise :class:`SpecError` when a value of ``robot`` (parameters substituted) is not physical.

    ``changed`` (a set of parameter symbols) limits the check to what depends on them: a robot
    that passed before and got new values for those parameters (``with_parameters``)."""
    values = robot.parameter_values

    def needed(x):
        return changed is None or bool(getattr(x, "free_symbols", set()) & changed)

    for name, T in (("base", robot.base), ("tool", robot.tool)):
        if needed(T):
            check_rigid(T, name, values)
    for k in range(3):
        if needed(robot.gravity[k]):
            _finite(robot.gravity[k], f"gravity[{k}]", values)
    for j in robot.joints:
        w = f"joint {j.name!r}"
        for M in (j.pre, j.post):
            if needed(M):
                for x in M:
                    _finite(x, w, values)
        axis = _matrix_values(j.twist, values) if needed(j.twist) and not j.multi_dof else None
        if axis is not None and (not np.all(np.isfinite(axis)) or np.abs(axis).max() < 1e-12):
            raise SpecError(f"{w}: the joint axis is zero or not finite{_values_used(j.twist, values)}")
        link = j.link
        if needed(link.mass):
            _at_least(link.mass, 0, f"{w}: the link mass", values)
        if needed(link.com):
            for x in link.com:
                _finite(x, f"{w}: the link COM", values)
        if needed(link.inertia):
            check_inertia_values(link.inertia, f"{w}: the link inertia", values)
        if needed(j.motor_inertia):
            _at_least(j.motor_inertia, 0, f"{w}: the motor inertia", values)
        if needed(j.gear_ratio):
            _finite(j.gear_ratio, f"{w}: the gear ratio", values)
            if numeric_value(j.gear_ratio, values) == 0:
                raise SpecError(f"{w}: the gear ratio must not be 0{_values_used(j.gear_ratio, values)}")
        for label, x in (("viscous", j.viscous), ("Coulomb", j.coulomb),
                         ("Coulomb (negative q̇)", 0 if j.coulomb_negative is None else j.coulomb_negative)):
            if needed(x):
                _at_least(x, 0, f"{w}: the {label} friction", values)
    return robot


__all__ = ["check_physical", "check_rigid", "check_inertia_values", "numeric_value"]
