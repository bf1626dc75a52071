"""The SymPy symbols symkin creates: distinct by construction, never found by their printed name.

A plain ``sympy.Symbol`` is identified by its name (and assumptions), so a joint named ``x_dot``
would *be* the velocity of joint ``x`` if velocities were named ``<joint>_dot``. symkin's symbols are
:class:`RobotSymbol` s instead, whose identity is ``(role, index, name)``:

* ``role`` -- :data:`POSITION` ``q_i``, :data:`VELOCITY` ``q̇_i``, :data:`ACCELERATION` ``q̈_i``,
  :data:`TORQUE` ``τ_i`` (``index`` = the joint's 0-based number), :data:`PARAMETER` (a spec
  parameter; ``index`` 0, its name identifies it within a robot) or :data:`STANDARD` (a standard
  dynamic parameter of identification, ``m_3``; ``index`` its column of the regressor);
* a ``RobotSymbol`` never equals a plain ``Symbol`` of the same name (``sp.Symbol("a1", real=True)``
  is not the robot's parameter ``a1``: ask the robot, ``robot.symbol("a1")``), nor one of another role.

The ``name`` is what SymPy's own printers show. :func:`joint_symbols` keeps the familiar names
(``x``, ``x_dot``, ``x_ddot``, ``tau_x``) and adds primes (``x_dot'``) where a name would repeat
another name of the same robot, so even ``str()`` tells them apart; symkin's printers
(:mod:`symkin.printing`) print joints by index (``q̇_1``) and disambiguate the rest.
"""
from __future__ import annotations

import math

import sympy as sp
from sympy.core.cache import cacheit

from .errors import SpecError
from .suggest import did_you_mean

POSITION, VELOCITY, ACCELERATION, TORQUE, PARAMETER = "q", "qd", "qdd", "tau", "parameter"
#: a standard dynamic parameter of identification (``m_3``, ``Izz_3``, ``fv_3``; index: its column)
STANDARD = "standard"
ROLES = (POSITION, VELOCITY, ACCELERATION, TORQUE, PARAMETER, STANDARD)
_ROLE_ORDER = {r: k for k, r in enumerate(ROLES)}
#: how :func:`joint_symbols` names each role's symbols (``{}`` is the joint's name)
NAME_FORMAT = {POSITION: "{}", VELOCITY: "{}_dot", ACCELERATION: "{}_ddot", TORQUE: "tau_{}"}


class RobotSymbol(sp.Symbol):
    """A real SymPy symbol identified by ``(role, index, name)``; see the module docstring."""

    __slots__ = ("role", "index")

    def __new__(cls, name: str, role: str, index: int = 0):
        if role not in _ROLE_ORDER:
            raise ValueError(f"unknown symbol role {role!r}")
        return RobotSymbol._cached(cls, str(name), role, int(index))

    @staticmethod
    @cacheit
    def _cached(cls, name, role, index):
        obj = sp.Symbol.__xnew__(cls, name, real=True)
        obj.role = role
        obj.index = index
        return obj

    def __getnewargs_ex__(self):
        return (self.name, self.role, self.index), {}

    def _hashable_content(self):
        return (self.name, self.role, self.index) + self._assumptions0

    @cacheit
    def sort_key(self, order=None):
        return (self.class_key(), (2, (self.name, _ROLE_ORDER[self.role], self.index)),
                sp.S.One.sort_key(), sp.S.One)

    def as_dummy(self):
        return sp.Dummy(self.name, real=True)


def parameter_symbol(name: str) -> RobotSymbol:
    """The symbol of the spec parameter ``name``."""
    return RobotSymbol(name, PARAMETER)


def joint_symbols(joint_names, role: str, taken=()) -> list:
    """One :class:`RobotSymbol` of ``role`` per joint, named by :data:`NAME_FORMAT`.

    A name that repeats one in ``taken`` (the other names of the robot: its joints, parameters and
    the symbols of the other roles) gets primes until it does not: joint ``x``'s velocity is
    ``x_dot'`` when a joint is named ``x_dot``.
    """
    used = set(map(str, taken))
    out = []
    for k, jname in enumerate(joint_names):
        name = NAME_FORMAT[role].format(jname)
        if role != POSITION:
            while name in used:
                name += "'"
        used.add(name)
        out.append(RobotSymbol(name, role, k))
    return out


def robot_symbols(joint_names, parameter_names=()) -> dict:
    """``{role: [symbol per joint]}`` for the four joint roles, every name unique within the robot."""
    taken = set(map(str, joint_names)) | set(map(str, parameter_names))
    out = {}
    for role in (POSITION, VELOCITY, ACCELERATION, TORQUE):
        out[role] = joint_symbols(joint_names, role, () if role == POSITION else taken)
        taken |= {s.name for s in out[role]}
    return out


def parameter_by_name(robot, key) -> RobotSymbol:
    """The parameter of ``robot`` that ``key`` names: a string, or the robot's own symbol.

    ``KeyError`` (with a message listing the parameters) for an unknown name, and for a SymPy symbol
    that is not the robot's -- ``sympy.Symbol("a1")`` is never silently taken for parameter ``a1``.
    """
    params = robot.parameters
    if isinstance(key, RobotSymbol) and key.role == PARAMETER and key in params:
        return key
    listing = ", ".join(s.name for s in params) or "none"
    if isinstance(key, sp.Basic):
        raise KeyError(f"{key!r} is not a parameter symbol of {robot.name}: pass the name "
                       f"({str(key)!r}) or robot.symbol({str(key)!r}) (parameters: {listing})")
    if isinstance(key, str):
        for s in params:
            if s.name == key:
                return s
    hint = did_you_mean(key, [s.name for s in params]) if isinstance(key, str) else ""
    raise KeyError(f"{robot.name} has no parameter {key!r}{hint} (parameters: {listing})")


def parameter_value(value, name: str):
    """A parameter's value as a float (``None`` stays ``None``: symbolic); ``ValueError`` unless finite and real."""
    if value is None:
        return None
    if isinstance(value, bool) or isinstance(value, str):
        raise SpecError(f"parameter {name}: {value!r} is not a number")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise SpecError(f"parameter {name}: {value!r} is not a real number") from None
    if not math.isfinite(x):
        raise SpecError(f"parameter {name}: {value!r} is not a finite number")
    return x


def is_robot_symbol(x, role: str | None = None) -> bool:
    return isinstance(x, RobotSymbol) and (role is None or x.role == role)


__all__ = ["RobotSymbol", "parameter_symbol", "joint_symbols", "robot_symbols", "parameter_by_name", "parameter_value", "is_robot_symbol",
           "POSITION", "VELOCITY", "ACCELERATION", "TORQUE", "PARAMETER"]
