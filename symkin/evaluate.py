"""Numeric evaluation of one quantity (what ``symkin eval`` prints).

Inputs are checked here (lengths, finiteness, needed vectors, free parameters) and
problems raise :class:`symkin.expr.SpecError` / ``ValueError`` with a message for the user.
"""
from __future__ import annotations

import numpy as np

QUANTITIES = ("fk", "jacobian", "M", "C", "g", "tau", "qdd")
NEEDS = {"fk": (), "jacobian": (), "M": (), "C": ("qd",), "g": (), "tau": ("qd", "qdd"),
         "qdd": ("qd", "tau")}


class InputError(ValueError):
    """A numeric input that does not fit the robot."""


def vector(value, n, name, expected=None):
    """A finite vector of ``n`` numbers; ``expected`` says what ``n`` is (default: the robot's joints)."""
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape[0] != n:
        raise InputError(f"--{name} has {v.shape[0]} values; {expected or f'the robot has {n} joints'}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"--{name} contains a value that is not a finite number")
    return v


def evaluate(robot, quantity, q, qd=None, qdd=None, tau=None, frame="base", point=None,
             params=None, friction=True):
    if quantity not in QUANTITIES:
        raise InputError(f"unknown quantity {quantity!r}; pick one of {', '.join(QUANTITIES)}")
    if params:
        try:
            robot = robot.with_parameters(params)
        except KeyError as exc:
            raise InputError(str(exc.args[0])) from None
    needed = robot.kinematic_symbols() if quantity in ("fk", "jacobian") else set(robot.free_parameters)
    missing = [s for s in robot.free_parameters if s in needed]
    if missing:
        raise InputError(f"parameter {missing[0]} has no value; give it with --param {missing[0]}=VALUE")
    # parameters the quantity does not depend on are passed as NaN (they cannot reach the result)
    pvec = [float("nan")] * len(robot.free_parameters)
    n = robot.n
    given = {"qd": qd, "qdd": qdd, "tau": tau}
    args = [vector(q, n, "q")]
    for k in NEEDS[quantity]:
        if given[k] is None:
            raise InputError(f"{quantity} needs --{k}")
        args.append(vector(given[k], n, k))
    if quantity == "fk":
        T = np.array(robot.numeric("fk")(*args, *_p(pvec)))
        if point is not None:
            p = vector(point, 3, "point", "a point is X,Y,Z in tool coordinates")
            return T[0:3, 0:3] @ p + T[0:3, 3]
        return T
    if quantity == "jacobian":
        return robot.numeric("jacobian", frame=str(frame))(*args, *_p(pvec))
    opts = {}
    if quantity in ("tau", "qdd"):
        opts["friction"] = bool(friction)
    out = robot.numeric(quantity, **opts)(*args, *_p(pvec))
    return np.asarray(out)


def _p(pvec):
    return [pvec] if pvec else []
