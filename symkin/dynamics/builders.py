"""Dynamics: ``M(q) qdd + C(q, qd) qd + g(q) + friction(qd) = tau``.

Two derivations of the same equations, both written once against the engines:

* :mod:`symkin.dynamics.lagrange` -- Euler-Lagrange from the link COM Jacobians (``M``, ``P``, ``g = dP/dq``,
  ``C`` from the Christoffel symbols of ``M``): the textbook truth, used for the symbolic
  (SymPy) results and as a check;
* :mod:`symkin.dynamics.recursive` -- recursive algorithms (RNEA for ``tau`` and ``g``, CRBA for ``M``, the
  Echeandia-Wensing recursion for the Christoffel ``C``, CRBA + ``L D L^T`` for ``qdd``): the
  fast CasADi SX functions ``robot.function("M" | "C" | "g" | "tau" | "qdd")``; the
  articulated-body algorithm is ``robot.function("qdd", method="aba")``.

Both include the reflected motor inertia ``r^2 Jm`` on the diagonal of ``M``. The friction
model is ``viscous * qd + coulomb * sign(qd)`` with the exact (discontinuous) sign,
``sign(0) = 0``; ``tau`` and ``qdd`` include it unless ``friction=False``. ``M``, ``C`` and ``g``
are rigid-body (plus motor inertia) terms only.

Each builder takes ``method="rnea"`` (default, recursive) or ``method="lagrange"``
(``robot.function("M", method="lagrange")``).
"""
from __future__ import annotations


import casadi as ca

from . import friction as fr
from . import lagrange as lag
from . import recursive as rb
from ..ldl import elimination_order
from ..choices import Choice
from ..kinematics.sx import chain_sx, make
from ..quantities import builder


class Method(Choice):
    RNEA = "rnea"            # the recursive algorithms (fast)
    LAGRANGE = "lagrange"    # Euler-Lagrange from the link Jacobians (textbook)
    ABA = "aba"              # qdd only: the articulated-body algorithm

    @classmethod
    def what(cls):
        return "dynamics method"

    @classmethod
    def hint(cls):
        return "rnea, lagrange (and aba for qdd)"


def _method(method, quantity) -> Method:
    m = Method.parse(method)
    if m is Method.ABA and quantity != "qdd":
        raise ValueError(f"method 'aba' computes qdd only, not {quantity}; pick rnea or lagrange")
    return m


# ----------------------------------------------------------------------------
# the SX tree and Lagrangian of a robot (cached with its functions)


def tree_sx(robot):
    """The robot's constants for :mod:`symkin.dynamics.recursive` in CasADi SX, and its input symbols."""
    key = ("dynamics", "tree_sx",)

    def compute():
        chain, s = chain_sx(robot)
        return (rb.compile_tree(chain), s)
    return robot.memo.get(key, compute)


def _no_lagrange(robot):
    if robot.multi_dof:
        raise ValueError(f"{robot.name} has multi-DoF joints: method 'lagrange' differentiates in q, which is not "
                         f"the velocity's coordinates here; use method 'rnea'")


def lagrangian_sx(robot):
    _no_lagrange(robot)
    key = ("dynamics", "lagrangian_sx",)

    def compute():
        chain, s = chain_sx(robot)
        return lag.Lagrangian(chain, s.q, s.qd)
    return robot.memo.get(key, compute)


def _col(items):
    return ca.vertcat(*[ca.SX(x) if not isinstance(x, ca.SX) else x for x in items])


def _mat(rows):
    return ca.vertcat(*[ca.horzcat(*[ca.SX(x) if not isinstance(x, ca.SX) else x for x in r]) for r in rows])


def _split(v, n):
    return [v[i] for i in range(n)]


# ----------------------------------------------------------------------------
# the assembled dynamics (lists in the tree's engine), shared by the CasADi builders and the SymPy results


def mass_matrix(tree, q, kin=None):
    """``M(q)`` (nested lists): CRBA plus the reflected motor inertia."""
    return fr.add_reflected_inertia(tree.chain, rb.crba(tree, q, kin))


def inverse_dynamics(tree, q, qd, qdd, friction=True, kin=None):
    """``tau = M qdd + C qd + g (+ friction)`` by RNEA (a list)."""
    E = tree.E
    tau = rb.rnea(tree, q, qd, qdd, kin=kin)
    for k, a in enumerate(fr.reflected_inertia(tree.chain)):
        if not E.is_zero(a):
            tau[k] = tau[k] + a * qdd[k]
    tau = fr.plus(tau, fr.armature_bias(tree.chain, qd))
    if friction:
        tau = [t + f for t, f in zip(tau, fr.friction_torque(tree.chain, qd))]
    return tau


def coriolis(tree, q, qd, kin=None):
    """``C(q, qd)`` (nested lists): the recursion's, plus the motor inertias' (:func:`symkin.dynamics.friction.armature_coriolis`)."""
    return fr.add_entries(tree.E, rb.coriolis_matrix(tree, q, qd, kin), fr.armature_coriolis(tree.chain, qd))


def forward_dynamics(tree, q, qd, tau, friction=True, kin=None, M=None, aba=False):
    """``qdd`` (a list): the structured solve ``L D L^T`` of the CRBA mass matrix, or (``aba=True``)
    Featherstone's articulated-body algorithm."""
    f = fr.friction_torque(tree.chain, qd) if friction else None
    drive = fr.armature_bias(tree.chain, qd)        # the motor inertia's velocity product (free-flyer, planar)
    if aba:
        tau = fr.plus(tau, [-d for d in drive])         # the integer 0s stay 0: plus leaves those entries
        tau = tau if f is None else [t - fi for t, fi in zip(tau, f)]
        return rb.aba(tree, q, qd, tau, fr.reflected_inertia(tree.chain), kin=kin)
    kin = kin or rb.Kinematics(tree, q, qd)
    M = mass_matrix(tree, q, kin) if M is None else M
    bias = fr.plus(rb.rnea(tree, q, qd, None, kin=kin), drive)
    if f is not None:
        bias = [b + fi for b, fi in zip(bias, f)]
    return rb.ldl_solve(M, [tau[i] - bias[i] for i in range(tree.n)], order=elimination_order(tree.n, tree.chain.parent))


# ----------------------------------------------------------------------------
# CasADi builders (registered in symkin.functions)


class _Fast:
    """The SX terms the fast builders share (kinematics, mass matrix, bias), built once per robot."""

    def __init__(self, robot):
        self.tree, self.s = tree_sx(robot)
        n = robot.n
        self.q, self.qd = _split(self.s.q, robot.nq), _split(self.s.qd, n)
        self._kin = None
        self._M = None

    @property
    def kin(self):
        if self._kin is None:
            self._kin = rb.Kinematics(self.tree, self.q, self.qd)
        return self._kin

    @property
    def M(self):
        if self._M is None:
            self._M = mass_matrix(self.tree, self.q, self.kin)
        return self._M


def _fast(robot) -> _Fast:
    key = ("dynamics", "dynamics_fast",)
    return robot.memo.get(key, lambda: _Fast(robot))


def _make(name, robot, s, in_names, out, out_name):
    """``functions.make`` after CasADi's common-subexpression elimination (M, C, qdd: 3-16 %
    fewer instructions; it also fixes the instruction order the generated code is diffed on)."""
    return make(name, robot, s, in_names, ca.cse(out), out_name)


@builder("M", inputs=("q",), kind="matrix", options=("method",),
         summary="M(q): the n x n joint-space mass matrix (reflected motor inertia on the diagonal)")
def _build_M(robot, chain, s, method="rnea"):
    if _method(method, "M") is Method.LAGRANGE:
        return make("M", robot, s, ("q",), lagrangian_sx(robot).M, "M")
    return _make("M", robot, s, ("q",), _mat(_fast(robot).M), "M")


@builder("C", inputs=("q", "qd"), kind="matrix", options=("method",),
         summary="C(q, qd): the Coriolis matrix from the Christoffel symbols of M (Mdot - 2C is skew)")
def _build_C(robot, chain, s, method="rnea"):
    if _method(method, "C") is Method.LAGRANGE:
        return make("C", robot, s, ("q", "qd"), lagrangian_sx(robot).C, "C")
    F = _fast(robot)
    return _make("C", robot, s, ("q", "qd"), _mat(coriolis(F.tree, F.q, F.qd, F.kin)), "C")


@builder("g", inputs=("q",), kind="vector", options=("method",),
         summary="g(q): the gravity torques")
def _build_g(robot, chain, s, method="rnea"):
    if _method(method, "g") is Method.LAGRANGE:
        return make("g", robot, s, ("q",), _plus_gravcomp(robot, chain, s, lagrangian_sx(robot).g), "g")
    F = _fast(robot)
    return _make("g", robot, s, ("q",), _plus_gravcomp(robot, chain, s, _col(rb.rnea(F.tree, F.q, kin=F.kin))), "g")


def _plus_gravcomp(robot, chain, s, x, sign=1):
    """``x + sign * dP_c/dq``: MuJoCo's gravity compensation of bodies (:mod:`symkin.dynamics.gravcomp`)."""
    from .gravcomp import torque
    t = torque(robot, chain, s.q) if robot.gravity_compensation else None
    return x if t is None else x + sign * t


@builder("tau", inputs=("q", "qd", "qdd"), kind="vector", options=("friction", "method"),
         summary="tau(q, qd, qdd) = M qdd + C qd + g + friction(qd): inverse dynamics")
def _build_tau(robot, chain, s, friction=True, method="rnea"):
    names = ("q", "qd", "qdd")
    if _method(method, "tau") is Method.LAGRANGE:
        return make("tau", robot, s, names, _plus_gravcomp(robot, chain, s, lagrangian_sx(robot).tau(s.qdd, friction=friction)), "tau")
    F = _fast(robot)
    out = inverse_dynamics(F.tree, F.q, F.qd, _split(s.qdd, robot.n), friction, kin=F.kin)
    return _make("tau", robot, s, names, _plus_gravcomp(robot, chain, s, _col(out)), "tau")


@builder("qdd", inputs=("q", "qd", "tau"), kind="vector", options=("friction", "method"),
         summary="qdd(q, qd, tau): forward dynamics (friction included, unless left out)")
def _build_qdd(robot, chain, s, friction=True, method="rnea", baumgarte=(0.0, 0.0)):
    """(A closed loop or a contact has its own builder, :func:`symkin.constraints.builders.constrained_qdd`;
    ``baumgarte`` is its option, accepted and unused here.)"""
    names = ("q", "qd", "tau")
    method = _method(method, "qdd")
    tau_in = _plus_gravcomp(robot, chain, s, s.tau, -1)          # the compensation acts as a torque
    if method is Method.LAGRANGE:
        return make("qdd", robot, s, names, ca.substitute(lagrangian_sx(robot).qdd(s.tau, friction=friction), s.tau,
                                                          tau_in), "qdd")
    F = _fast(robot)
    tau = _split(tau_in, robot.n)
    if method is Method.ABA:
        out = forward_dynamics(F.tree, F.q, F.qd, tau, friction, kin=F.kin, aba=True)
        return _make("qdd_aba", robot, s, names, _col(out), "qdd")
    out = forward_dynamics(F.tree, F.q, F.qd, tau, friction, kin=F.kin, M=F.M)
    return _make("qdd", robot, s, names, _col(out), "qdd")


@builder("friction", inputs=("qd",), kind="vector", exportable=False,
         summary="tau_f(qd) = fv qd + fc sign(qd) (+ asymmetry, offset): the friction torques")
def _build_friction(robot, chain, s):
    return make("friction", robot, s, ("qd",), lag.friction_torque(chain, s.qd), "tau_friction")


@builder("kinetic_energy", inputs=("q", "qd"), kind="scalar", exportable=False,
         summary="K(q, qd) = qd^T M qd / 2")
def _build_K(robot, chain, s):
    M = _mat(_fast(robot).M)
    return make("kinetic_energy", robot, s, ("q", "qd"), (s.qd.T @ M @ s.qd) / 2, "K")


@builder("potential_energy", inputs=("q",), kind="scalar", exportable=False,
         summary="P(q) = -sum m_i g^T p_ci, with g(q) = dP/dq")
def _build_P(robot, chain, s):
    from .gravcomp import potential
    P = lag.potential_energy(chain, s.q)
    Pc = potential(robot, chain, s.q)
    return make("potential_energy", robot, s, ("q",), P if Pc is None else P + Pc, "P")


# ----------------------------------------------------------------------------
# symbolic (SymPy) Lagrangian of a robot, for RobotMethods


def lagrangian_sympy(robot, numeric=False) -> lag.Lagrangian:
    _no_lagrange(robot)
    key = ("dynamics", "lagrangian_sympy", numeric)
    return robot.memo.get(key, lambda: lag.Lagrangian(robot.chain(numeric), robot.q, robot.qd))


__all__ = ["Method", "tree_sx", "lagrangian_sx", "lagrangian_sympy", "mass_matrix", "coriolis", "inverse_dynamics",
           "forward_dynamics", "symbolic"]


def _gravcomp_sympy(robot, chain, q, g):
    from .gravcomp import torque
    t = torque(robot, chain, q) if robot.gravity_compensation else None
    return g if t is None else g + t


def _unit(n, k):
    return [1 if i == k else 0 for i in range(n)]


def _tree_sympy(robot, numeric, chain):
    key = ("dynamics", "tree_sympy", bool(numeric))
    return robot.memo.get(key, lambda: rb.compile_tree(chain))


def symbolic(robot, what, numeric=False, method="rnea"):
    """One symbolic (SymPy) dynamics quantity of ``robot``; see :class:`symkin.robot.Robot`.

    ``what``: ``M``, ``C``, ``christoffel``, ``g``, ``friction``, ``K``, ``P``, ``tau``,
    ``tau_rigid``, ``qdd``, ``qdd_rigid``.
    """
    import sympy as sp
    method = _method(method, "qdd" if what in ("qdd", "qdd_rigid") else what)
    chain = robot.chain(numeric)
    q, qd, qdd = robot.q, robot.qd, robot.qdd
    n = robot.n
    if method is Method.ABA:           # forward dynamics without a symbolic solve
        tree = _tree_sympy(robot, numeric, chain)
        return sp.Matrix(forward_dynamics(tree, list(q), list(qd), list(robot.tau_symbols), what == "qdd", aba=True))
    if what == "friction":
        return lag.friction_torque(chain, qd)
    if what == "P":
        from .gravcomp import potential
        Pc = potential(robot, chain, list(q))
        return lag.potential_energy(chain, q) + (0 if Pc is None else Pc)
    get = (lambda w: robot._dyn(w, numeric, method, False))
    if what in ("tau", "tau_rigid"):
        mm = chain.E.mm                 # SymPy's product without its 0 * x tests of every entry
        out = mm(get("M"), qdd) + mm(get("C"), qd) + get("g")
        return out + get("friction") if what == "tau" else out
    if what in ("qdd", "qdd_rigid"):
        rhs = robot.tau_symbols - chain.E.mm(get("C"), qd) - get("g")
        if what == "qdd":
            rhs = rhs - get("friction")
        return get("M").LUsolve(rhs)
    if what == "K":
        return chain.E.mm(chain.E.mm(qd.T, get("M")), qd)[0, 0] / 2
    if method is Method.LAGRANGE:
        L = lagrangian_sympy(robot, numeric)
        return {"M": lambda: L.M, "C": lambda: L.C, "g": lambda: _gravcomp_sympy(robot, chain, list(q), L.g),
                "christoffel": lambda: L.christoffel}[what]()
    tree = _tree_sympy(robot, numeric, chain)
    ql = list(q)
    if what == "M":
        return sp.Matrix(mass_matrix(tree, ql))
    if what == "g":
        return _gravcomp_sympy(robot, chain, ql, sp.Matrix(rb.rnea(tree, ql)))
    if what == "C":
        return sp.Matrix(coriolis(tree, ql, list(qd)))
    if what == "christoffel":
        # C is linear in qd, so C(q, e_k)_ij = c[i][j][k]
        cols = [coriolis(tree, ql, _unit(n, k)) for k in range(n)]
        return [[[cols[k][i][j] for k in range(n)] for j in range(n)] for i in range(n)]
    raise ValueError(f"unknown dynamics quantity {what!r}")

