"""Numeric evaluation of one quantity (what ``symkin eval`` prints).

Inputs are checked here (lengths, finiteness, needed vectors, free parameters) and
problems raise :class:`symkin.errors.SpecError` / ``ValueError`` with a message for the user.
"""
from __future__ import annotations

from .floating import unit_errors

import numpy as np

from . import functions
from .errors import InputError

def vector(value, n, name, expected=None):
    """A finite vector of ``n`` numbers; ``expected`` says what ``n`` is (default: the robot's joints)."""
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape[0] != n:
        raise InputError(f"--{name} has {v.shape[0]} values; {expected or f'the robot has {n} joints'}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"--{name} contains a value that is not a finite number")
    return v


def _dims(robot, which):
    return (f"{robot.name} has nq = {robot.nq} configuration entries and nv = {robot.nv} velocity entries "
            f"(docs/conventions.md)" if which == "nq" else
            f"velocities, accelerations and torques have nv = {robot.nv} entries (nq = {robot.nq})")


def configuration(robot, q, name="q"):
    """``q`` checked: ``nq`` finite numbers whose quaternions (and ``cos, sin`` pairs) are unit to 1e-6."""
    if not robot.multi_dof:
        size = np.asarray(q, dtype=float).size
        if size != robot.n and len(robot.tips) > 1:
            from .suggest import length_hint
            hint = length_hint(robot, size)
            return vector(q, robot.n, name, f"the robot has {robot.n} joints{hint}" if hint else None)
        return vector(q, robot.n, name)
    v = vector(q, robot.nq, name, _dims(robot, "nq"))
    bad = unit_errors(robot, v)
    if bad:
        joint, norm = bad[0]
        raise InputError(f"--{name}: the quaternion of joint {joint!r} has norm {norm:.9g}, not 1 "
                         f"(a rotation needs a unit quaternion [qx, qy, qz, qw])")
    return v


def evaluate(robot, quantity, q, qd=None, qdd=None, tau=None, frame="base", point=None,
             params=None, friction=True, wrench=None, link=None):
    """The value of ``quantity`` (a name of :func:`symkin.quantities.evaluable`) at one state, NumPy."""
    spec = functions.evaluable_quantity(quantity)
    if params:
        try:
            robot = robot.with_parameters(params)
        except KeyError as exc:
            raise InputError(str(exc.args[0])) from None
    needed = robot.kinematic_symbols() if spec.kinematic else set(robot.free_parameters)
    missing = [s for s in robot.free_parameters if s in needed]
    if missing:
        raise InputError(f"parameter {missing[0]} has no value; give it with --param {missing[0]}=VALUE")
    # parameters the quantity does not depend on are passed as NaN (they cannot reach the result)
    pvec = [float("nan")] * len(robot.free_parameters)
    n = robot.n
    given = {"q": configuration(robot, q), "qd": qd, "qdd": qdd, "tau": tau, "wrench": wrench}   # q checked always
    args = []
    for k in spec.inputs:
        if given[k] is None:
            raise InputError(f"{quantity} needs --{k}")
        if k == "wrench":
            args.append(vector(wrench, 6, "wrench", "a wrench is FX,FY,FZ,MX,MY,MZ (force first)"))
        elif k == "q":
            args.append(given[k])
        else:
            args.append(vector(given[k], n, k, _dims(robot, "nv") if robot.multi_dof else None))
    opts = {}
    if "frame" in spec.options:
        opts["frame"] = str(frame)
    if "friction" in spec.options:
        opts["friction"] = bool(friction)
    if "link" in spec.options:
        try:
            opts["link"] = robot.link(link).name
        except ValueError as exc:
            raise InputError(str(exc).replace("link=...", "--link")) from None
    elif link is not None:
        raise InputError(f"{quantity} takes no --link (it is a quantity of the whole robot)")
    try:
        f = robot.numeric(quantity, **opts)
    except ValueError as exc:           # the quantity does not exist for this robot (a builder refused)
        raise InputError(f"{quantity}: {exc}") from None
    out = np.asarray(f(*args, *_p(pvec)))
    if "point" in spec.extras and point is not None:        # fk: the point's world coordinates
        p = vector(point, 3, "point", "a point is X,Y,Z in tool coordinates")
        return out[0:3, 0:3] @ p + out[0:3, 3]
    return out


def _p(pvec):
    return [pvec] if pvec else []
