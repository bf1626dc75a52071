"""Dynamics: ``M(q) qdd + C(q, qd) qd + g(q) + friction(qd) = tau``.

Two derivations of the same equations, both written once against the engines:

* :mod:`symkin.lagrange` -- Euler-Lagrange from the link COM Jacobians (``M``, ``P``, ``g = dP/dq``,
  ``C`` from the Christoffel symbols of ``M``): the textbook truth, used for the symbolic
  (SymPy) results and as a check;
* :mod:`symkin.rnea` -- recursive algorithms (RNEA for ``tau`` and ``g``, CRBA for ``M``, the
  Echeandia-Wensing recursion for the Christoffel ``C``, CRBA + ``L D L^T`` for ``qdd``): the
  fast CasADi SX functions ``robot.function("M" | "C" | "g" | "tau" | "qdd")``.

Both include the reflected motor inertia ``r^2 Jm`` on the diagonal of ``M``. The friction
model is ``viscous * qd + coulomb * sign(qd)`` with the exact (discontinuous) sign,
``sign(0) = 0``; ``tau`` and ``qdd`` include it unless ``friction=False``. ``M``, ``C`` and ``g``
are rigid-body (plus motor inertia) terms only.

Each builder takes ``method="rnea"`` (default, recursive) or ``method="lagrange"``
(``robot.function("M", method="lagrange")``).
"""
from __future__ import annotations

import enum

import casadi as ca

from . import lagrange as lag
from . import rnea as rb
from .engines import CASADI
from .functions import builder, chain_sx, make


class Method(str, enum.Enum):
    RNEA = "rnea"            # the recursive algorithms (fast)
    LAGRANGE = "lagrange"    # Euler-Lagrange from the link Jacobians (textbook)

    @classmethod
    def parse(cls, value) -> "Method":
        if isinstance(value, Method):
            return value
        try:
            return cls(str(value).lower())
        except ValueError:
            raise ValueError(f"unknown dynamics method {value!r}; pick one of rnea, lagrange") from None


# ----------------------------------------------------------------------------
# the SX tree and Lagrangian of a robot (cached with its functions)


def tree_sx(robot):
    """The robot's constants for :mod:`symkin.rnea` in CasADi SX, and its input symbols."""
    key = ("tree_sx",)
    if key not in robot._cache:
        _, s = chain_sx(robot)
        robot._cache[key] = (rb.compile_tree(robot, CASADI, s.param_map), s)
    return robot._cache[key]


def lagrangian_sx(robot):
    key = ("lagrangian_sx",)
    if key not in robot._cache:
        chain, s = chain_sx(robot)
        robot._cache[key] = lag.Lagrangian(chain, s.q, s.qd)
    return robot._cache[key]


def _col(items):
    return ca.vertcat(*[ca.SX(x) if not isinstance(x, ca.SX) else x for x in items])


def _mat(rows):
    return ca.vertcat(*[ca.horzcat(*[ca.SX(x) if not isinstance(x, ca.SX) else x for x in r]) for r in rows])


def _split(v, n):
    return [v[i] for i in range(n)]


def friction_list(tree, qd):
    out = []
    for i, b in enumerate(tree.bodies):
        f = b.viscous * qd[i]
        if not _zero(b.coulomb):
            f = f + b.coulomb * ca.sign(qd[i])
        out.append(f)
    return out


def _zero(x):
    try:
        return bool(ca.SX(x).is_zero())
    except (TypeError, RuntimeError, NotImplementedError):
        return False


def _armature_add(tree, M):
    for i, b in enumerate(tree.bodies):
        if not _zero(b.armature):
            M[i][i] = M[i][i] + b.armature
    return M


# ----------------------------------------------------------------------------
# fast expressions (lists of SX), shared by the builders


def fast_M(tree, q, kin=None):
    return _armature_add(tree, rb.crba(tree, q, kin))


def fast_tau(tree, q, qd, qdd, friction=True, kin=None):
    tau = rb.rnea(tree, q, qd, qdd, kin=kin)
    for i, b in enumerate(tree.bodies):
        if not _zero(b.armature):
            tau[i] = tau[i] + b.armature * qdd[i]
    if friction:
        tau = [t + f for t, f in zip(tau, friction_list(tree, qd))]
    return tau


def fast_qdd(tree, q, qd, tau, friction=True):
    kin = rb.Kinematics(tree, q, qd)
    M = fast_M(tree, q, kin)
    bias = rb.rnea(tree, q, qd, None, kin=kin)
    if friction:
        bias = [b + f for b, f in zip(bias, friction_list(tree, qd))]
    return rb.ldl_solve(M, [tau[i] - bias[i] for i in range(tree.n)])


# ----------------------------------------------------------------------------
# CasADi builders (registered in symkin.functions)


@builder("M")
def _build_M(robot, chain, s, method="rnea"):
    if Method.parse(method) is Method.LAGRANGE:
        out = lagrangian_sx(robot).M
    else:
        tree, _ = tree_sx(robot)
        out = _mat(fast_M(tree, _split(s.q, robot.n)))
    return make("M", robot, s, ("q",), out, "M")


@builder("C")
def _build_C(robot, chain, s, method="rnea"):
    if Method.parse(method) is Method.LAGRANGE:
        out = lagrangian_sx(robot).C
    else:
        tree, _ = tree_sx(robot)
        n = robot.n
        out = _mat(rb.coriolis_matrix(tree, _split(s.q, n), _split(s.qd, n)))
    return make("C", robot, s, ("q", "qd"), out, "C")


@builder("g")
def _build_g(robot, chain, s, method="rnea"):
    if Method.parse(method) is Method.LAGRANGE:
        out = lagrangian_sx(robot).g
    else:
        tree, _ = tree_sx(robot)
        out = _col(rb.rnea(tree, _split(s.q, robot.n)))
    return make("g", robot, s, ("q",), out, "g")


@builder("tau")
def _build_tau(robot, chain, s, friction=True, method="rnea"):
    if Method.parse(method) is Method.LAGRANGE:
        out = lagrangian_sx(robot).tau(s.qdd, friction=friction)
    else:
        tree, _ = tree_sx(robot)
        n = robot.n
        out = _col(fast_tau(tree, _split(s.q, n), _split(s.qd, n), _split(s.qdd, n), friction))
    return make("tau", robot, s, ("q", "qd", "qdd"), out, "tau")


@builder("qdd")
def _build_qdd(robot, chain, s, friction=True, method="rnea"):
    if Method.parse(method) is Method.LAGRANGE:
        out = lagrangian_sx(robot).qdd(s.tau, friction=friction)
    else:
        tree, _ = tree_sx(robot)
        n = robot.n
        out = _col(fast_qdd(tree, _split(s.q, n), _split(s.qd, n), _split(s.tau, n), friction))
    return make("qdd", robot, s, ("q", "qd", "tau"), out, "qdd")


@builder("friction")
def _build_friction(robot, chain, s):
    return make("friction", robot, s, ("qd",), lag.friction_torque(chain, s.qd), "tau_friction")


@builder("kinetic_energy")
def _build_K(robot, chain, s):
    tree, _ = tree_sx(robot)
    M = _mat(fast_M(tree, _split(s.q, robot.n)))
    return make("kinetic_energy", robot, s, ("q", "qd"), (s.qd.T @ M @ s.qd) / 2, "K")


@builder("potential_energy")
def _build_P(robot, chain, s):
    return make("potential_energy", robot, s, ("q",), lag.potential_energy(chain, s.q), "P")


# ----------------------------------------------------------------------------
# symbolic (SymPy) Lagrangian of a robot, for RobotMethods


def lagrangian_sympy(robot, numeric=False) -> lag.Lagrangian:
    key = ("lagrangian_sympy", numeric)
    if key not in robot._cache:
        robot._cache[key] = lag.Lagrangian(robot.chain(numeric), robot.q, robot.qd)
    return robot._cache[key]


__all__ = ["Method", "tree_sx", "lagrangian_sx", "lagrangian_sympy", "fast_M", "fast_tau", "fast_qdd"]
