"""CasADi builders of the dynamics derivatives: ``dtau_dq``, ``dtau_dqd``, ``dqdd_dq``, ``dqdd_dqd``,
``dqdd_dtau``, ``Minv`` and the multi-output ``rnea_derivatives(q, qd, qdd) -> (dtau_dq, dtau_dqd, M)``
and ``aba_derivatives(q, qd, tau) -> (dqdd_dq, dqdd_dqd, Minv)``.

Each is built two ways from the same SX recursions: by the analytical recursions of
:mod:`symkin.dynamics.derivatives` (``method="analytic"``) and by CasADi's algorithmic
differentiation of the SX ``tau`` / ``qdd`` graphs (``method="ad"``). The default,
``method="auto"``, builds both and keeps the one with fewer SX instructions (what the export
compiles), the analytical one on a tie.

Friction (``friction=True``, the default, as for ``tau`` and ``qdd``): the viscous term adds
``diag(fv)`` to ``dtau/dqd``; the Coulomb term ``fc sign(qd)`` has derivative 0 away from
``qd = 0`` (and none at 0), which is what both methods give. The reflected motor inertia is in
``M``, ``Minv`` and hence in the forward-dynamics derivatives. ``dtau/dqdd`` is ``M`` and
``dqdd/dtau`` is ``Minv``.
"""
from __future__ import annotations

import casadi as ca

from ..model import Memo
from . import friction as fr
from . import recursive as rb
from .builders import _col, _fast, _mat, _split, _tree_sympy, forward_dynamics, inverse_dynamics
from .derivatives import Bias, Motions, World, ldl_inverse, minverse, rnea_derivatives
from ..choices import Choice
from ..quantities import builder

RNEA_OUTPUTS = ("dtau_dq", "dtau_dqd", "M")
ABA_OUTPUTS = ("dqdd_dq", "dqdd_dqd", "Minv")


class Differentiation(Choice):
    AUTO = "auto"            # the one of the two with fewer SX instructions
    ANALYTIC = "analytic"    # the analytical recursions (Carpentier & Mansard 2018)
    AD = "ad"                # CasADi's algorithmic differentiation of the SX recursions

    @classmethod
    def what(cls):
        return "differentiation method"


def viscous(chain) -> list:
    """``d tau_friction / d qd``: the viscous coefficient of every coordinate (Coulomb: 0 away from 0)."""
    return [chain.viscous[chain.coordinate_body(k)] for k in range(chain.n)]


def _plus_diagonal(A, d, E):
    for k, x in enumerate(d):
        if not E.is_zero(x):
            A[k][k] = A[k][k] + x
    return A


class DerivativeTerms:
    """The SX terms of one robot's derivative functions (built on demand, cached on the robot)."""

    def __init__(self, robot):
        self.F = F = _fast(robot)
        self.tree, self.s, self.n = F.tree, F.s, robot.n
        self.E = self.tree.E
        self.armature = fr.reflected_inertia(self.tree.chain)
        self._memo = Memo(namespaces=None)
        self.chosen = {}          # _build's record: which candidate a function was built from

    def instructions(self, outputs, *in_names) -> int:
        """The SX instruction count of a function of ``in_names`` (and ``p``) with these outputs."""
        _, args = self.s.inputs(*in_names)
        return ca.Function("count", args, ca.cse(list(outputs))).n_instructions()

    def _get(self, key, compute):
        return self._memo.get(key, compute)

    @property
    def world(self) -> World:
        """The :class:`World` in the frame of body 0 or 1, whichever gives ``rnea_derivatives`` fewer
        instructions (the frame near the base whose neighbours' placements stay sparse); body 0's when both
        belong to one multi-DoF joint (they share its child frame)."""

        def compute():
            bodies = self.tree.bodies
            same = len(bodies) > 1 and bodies[1].multi is not None and bodies[1].multi[1] > 0   # one joint's frame
            frames = [0, 1] if self.tree.nb > 1 and not same else [0]
            if len(frames) == 1:
                return World(self.tree, self.F.kin, 0)
            counts = {}
            for c in frames:
                W = World(self.tree, self.F.kin, c)
                _, dq, dv, M = rnea_derivatives(self.tree, self.F.q, self.F.qd, _split(self.s.qdd, self.n), world=W)
                counts[c] = (self.instructions([_mat(dq), _mat(dv), _mat(M)], "q", "qd", "qdd"), W)
            return min(counts.values(), key=lambda x: x[0])[1]
        return self._get("world", compute)

    def minv(self, method="auto"):
        """``M^-1`` (nested lists): ``"aba"`` the articulated-body recursion, ``"ldl"`` CRBA and ``L D L^T``,
        ``"auto"`` the one with fewer SX instructions."""
        if method == "auto":
            def compute():
                counts = {m: self.instructions([_mat(self.minv(m))], "q") for m in self.minv_methods()}
                return self.minv(min(counts, key=counts.get))
            return self._get(("minv", "auto"), compute)
        if method == "aba" and not self.tree.chain.mimic:
            return self._get(("minv", "aba"), lambda: minverse(self.tree, self.F.q, self.armature, kin=self.F.kin,
                                                               world=self.world))
        return self._get(("minv", "ldl"), lambda: ldl_inverse(self.F.M))

    def minv_methods(self):
        return ["ldl"] if self.tree.chain.mimic else ["aba", "ldl"]

    # -- analytical recursions (nested lists)
    def rnea_analytic(self, qdd, friction, mass_matrix=True, bias=None):
        _, dq, dv, M = rnea_derivatives(self.tree, self.F.q, self.F.qd, qdd, mass_matrix=mass_matrix,
                                        world=self.world, bias=bias)
        if friction:
            dv = _plus_diagonal(dv, viscous(self.tree.chain), self.E)
        dv = fr.add_entries(self.E, dv, fr.armature_bias_jacobian(self.tree.chain, self.F.qd))
        if M is not None:
            M = _plus_diagonal(M, self.armature, self.E)
        return dq, dv, M

    def analytic_rnea(self, friction):
        return self._get(("rnea", friction), lambda: [_mat(x) for x in
                                                       self.rnea_analytic(_split(self.s.qdd, self.n), friction)])

    def analytic_aba(self, friction):
        return self._get(("aba", friction), lambda: minv_products(self.analytic_aba_parts(friction)))

    def analytic_aba_parts(self, friction):
        """``(dtau/dq, dtau/dqd, Minv)`` (SX), the ``dtau`` of the analytical recursions at the forward-dynamics
        ``qdd``: the forward-dynamics derivatives are ``(-Minv dtau/dq, -Minv dtau/dqd, Minv)``."""
        def compute():
            F, tree, n = self.F, self.tree, self.n
            Minv = self.minv()
            W = self.world
            qdb = tree.body_rates(F.qd)
            B = Bias(tree, W, Motions(tree, W, qdb), qdb)
            bias = fr.plus(tree.project(B.tau), fr.armature_bias(tree.chain, F.qd))
            if friction:
                bias = [b + f for b, f in zip(bias, fr.friction_torque(tree.chain, F.qd))]
            rhs = [self.s.tau[k] - bias[k] for k in range(n)]
            qdd = [sum((Minv[i][j] * rhs[j] for j in range(n)), 0) for i in range(n)]
            dq, dv, _ = self.rnea_analytic(qdd, friction, mass_matrix=False, bias=B)
            return [_mat(dq), _mat(dv), _mat(Minv)]
        return self._get(("aba_parts", friction), compute)

    def tangent_aba(self, friction):
        """``(-Minv dtau/dq, -Minv dtau/dqd, Minv)`` at the forward-dynamics ``qdd``, the ``dtau`` taken
        in the tangent space (robots with multi-DoF joints)."""
        return self._get(("tangent_aba", friction), lambda: minv_products(self.tangent_aba_parts(friction)))

    def tangent_aba_parts(self, friction):
        """``(dtau/dq, dtau/dqd, Minv)`` of :meth:`tangent_aba` (the AD of ``tau`` at the forward-dynamics ``qdd``)."""
        def compute():
            s = self.s
            qdd = self.qdd_sx(friction)
            dq, dv = (ca.substitute(J, s.qdd, qdd) for J in self.ad("rnea", friction, [0, 1]))
            return [dq, dv, _mat(self.minv())]
        return self._get(("tangent_aba_parts", friction), compute)

    # -- algorithmic differentiation of the SX graphs
    def tau_sx(self, friction):
        F = self.F
        return self._get(("tau", friction), lambda: _col(inverse_dynamics(
            self.tree, F.q, F.qd, _split(self.s.qdd, self.n), friction, kin=F.kin)))

    def qdd_sx(self, friction):
        F = self.F
        return self._get(("qdd", friction), lambda: _col(forward_dynamics(
            self.tree, F.q, F.qd, _split(self.s.tau, self.n), friction, kin=F.kin, M=F.M)))

    def ad(self, of, friction, pick):
        """Jacobians of ``tau`` (``of="rnea"``: in q, qd, qdd) or ``qdd`` (``"aba"``: in q, qd, tau):
        the blocks ``pick``, from one Jacobian in the stacked inputs when there are several (CasADi then
        sweeps once per output, which is the cheaper)."""
        s = self.s
        y = self.tau_sx(friction) if of == "rnea" else self.qdd_sx(friction)
        xs = [s.q, s.qd, s.qdd if of == "rnea" else s.tau]
        chain = self.tree.chain
        if chain.multi_dof:     # in the tangent space: d y(q (+) dv) / d dv = dy/dq T(q)
            T = _tangent(chain, s.q, self.n)
            out = []
            for k in pick:
                J = ca.jacobian(y, xs[k])
                out.append(J @ T if k == 0 else J)
            return out
        if len(pick) == 1:
            return [ca.jacobian(y, xs[pick[0]])]
        J = ca.jacobian(y, ca.vertcat(*xs))
        n = self.n
        return [J[:, k * n:(k + 1) * n] for k in pick]


def minv_products(parts):
    """``[-Minv X_1, -Minv X_2, Minv]`` of ``parts = [X_1, X_2, Minv]`` (SX): the products in CasADi (C++), not
    scalar by scalar in Python. The generated C computes the same products in a loop of its own
    (:func:`aba_parts`)."""
    X1, X2, Mi = parts
    return [-(Mi @ X1), -(Mi @ X2), Mi]


def _tangent(chain, q, nv):
    """The ``nq x nv`` map ``d (q (+) dv) / d dv`` at 0, column by column from :meth:`Chain.q_rate`."""
    return ca.horzcat(*[chain.q_rate(q, [1 if r == c else 0 for r in range(nv)]) for c in range(nv)])


def terms(robot) -> DerivativeTerms:
    key = ("dynamics", "derivative_terms")
    return robot.memo.get(key, lambda: DerivativeTerms(robot))


def _build(robot, s, name, in_names, out_names, candidates, method, record=None):
    """The function of the candidate (``{method: () -> [SX outputs]}``) with the fewest instructions;
    ``record``: a key under which the chosen candidate's name is kept (:func:`aba_parts`)."""
    m = Differentiation.parse(method)
    names, args = s.inputs(*in_names)
    best = chosen = None
    for key in (list(candidates) if m is Differentiation.AUTO else [m.value]):
        f = ca.Function(f"{robot.name}_{name}", args, ca.cse(list(candidates[key]())), names, list(out_names))
        if best is None or f.n_instructions() < best.n_instructions():
            best, chosen = f, key
    if record is not None:
        terms(robot).chosen[record] = chosen
    return best


def _rnea_candidates(robot, friction, pick):
    T = terms(robot)
    return {"analytic": lambda: [T.analytic_rnea(friction)[k] for k in pick],
            "ad": lambda: T.ad("rnea", friction, pick)}


def _aba_candidates(robot, friction, pick):
    T = terms(robot)
    if robot.multi_dof:       # AD of ABA itself is far longer: the chain rule on the tangent-space AD of rnea
        return {"analytic": lambda: [T.analytic_aba(friction)[k] for k in pick],
                "ad": lambda: [T.tangent_aba(friction)[k] for k in pick]}
    return {"analytic": lambda: [T.analytic_aba(friction)[k] for k in pick],
            "ad": lambda: T.ad("aba", friction, pick)}


_RNEA_IN = ("q", "qd", "qdd")
_ABA_IN = ("q", "qd", "tau")
_OPTS = ("friction", "method")


@builder("dtau_dq", inputs=_RNEA_IN, kind="matrix", options=_OPTS,
         summary="d tau / d q (n x n): the partial derivative of inverse dynamics in q")
def _build_dtau_dq(robot, chain, s, friction=True, method="auto"):
    return _build(robot, s, "dtau_dq", _RNEA_IN, ["dtau_dq"], _rnea_candidates(robot, friction, [0]), method)


@builder("dtau_dqd", inputs=_RNEA_IN, kind="matrix", options=_OPTS,
         summary="d tau / d qd (n x n): the partial derivative of inverse dynamics in qd (viscous friction "
                 "on the diagonal)")
def _build_dtau_dqd(robot, chain, s, friction=True, method="auto"):
    return _build(robot, s, "dtau_dqd", _RNEA_IN, ["dtau_dqd"], _rnea_candidates(robot, friction, [1]), method)


@builder("dqdd_dq", inputs=_ABA_IN, kind="matrix", options=_OPTS,
         summary="d qdd / d q (n x n) = -M^-1 d tau / d q at the forward-dynamics qdd")
def _build_dqdd_dq(robot, chain, s, friction=True, method="auto"):
    return _build(robot, s, "dqdd_dq", _ABA_IN, ["dqdd_dq"], _aba_candidates(robot, friction, [0]), method)


@builder("dqdd_dqd", inputs=_ABA_IN, kind="matrix", options=_OPTS,
         summary="d qdd / d qd (n x n) = -M^-1 d tau / d qd at the forward-dynamics qdd")
def _build_dqdd_dqd(robot, chain, s, friction=True, method="auto"):
    return _build(robot, s, "dqdd_dqd", _ABA_IN, ["dqdd_dqd"], _aba_candidates(robot, friction, [1]), method)


class InverseMethod(Choice):
    AUTO = "auto"    # the one of the two with fewer SX instructions
    ABA = "aba"      # the articulated-body recursion (Carpentier 2018; Pinocchio's computeMinverse)
    LDL = "ldl"      # the composite-rigid-body M and its L D L^T factors

    @classmethod
    def what(cls):
        return "inverse mass matrix method"


def _build_inverse(robot, s, name, method):
    m = InverseMethod.parse(method).value
    names, args = s.inputs("q")
    return ca.Function(f"{robot.name}_{name}", args, [ca.cse(_mat(terms(robot).minv(m)))], names, [name])


@builder("dqdd_dtau", inputs=("q",), kind="matrix", options=("method",),
         summary="d qdd / d tau (n x n) = M^-1")
def _build_dqdd_dtau(robot, chain, s, method="auto"):
    return _build_inverse(robot, s, "dqdd_dtau", method)


@builder("Minv", inputs=("q",), kind="matrix", options=("method",),
         summary="M^-1(q) (n x n): the inverse mass matrix (the articulated-body recursion or L D L^T of M, "
                 "whichever is shorter)")
def _build_Minv(robot, chain, s, method="auto"):
    return _build_inverse(robot, s, "Minv", method)


@builder("rnea_derivatives", inputs=_RNEA_IN, kind="matrix", options=_OPTS, evaluable=False,
         summary="(dtau_dq, dtau_dqd, M) at (q, qd, qdd): the partial derivatives of inverse dynamics "
                 "in one pass (dtau/dqdd = M)")
def _build_rnea_derivatives(robot, chain, s, friction=True, method="auto"):
    return _build(robot, s, "rnea_derivatives", _RNEA_IN, RNEA_OUTPUTS,
                  _rnea_candidates(robot, friction, [0, 1, 2]), method)


@builder("aba_derivatives", inputs=_ABA_IN, kind="matrix", options=_OPTS, evaluable=False,
         summary="(dqdd_dq, dqdd_dqd, Minv) at (q, qd, tau): the partial derivatives of forward dynamics "
                 "in one pass (dqdd/dtau = M^-1)")
def _build_aba_derivatives(robot, chain, s, friction=True, method="auto"):
    return _build(robot, s, "aba_derivatives", _ABA_IN, ABA_OUTPUTS,
                  _aba_candidates(robot, friction, [0, 1, 2]), method, record=("aba_derivatives", friction, method))


def aba_parts(robot, friction=True, method="auto"):
    """The CasADi function ``(q, qd, tau[, p]) -> (X_1, X_2, Minv)`` whose :func:`minv_products` are exactly the
    outputs of ``robot.function("aba_derivatives", friction=friction, method=method)`` (the same SX terms, the
    two products ``-Minv X`` left out), or None when that function was not built that way (the algorithmic
    differentiation of a fixed-base robot's ``qdd``). The generated C evaluates these parts and the two
    products in a loop of its own (:mod:`symkin.codegen.c`), which the compiler vectorises. Built once per
    robot and options (kept in the robot's memo)."""
    return robot.memo.get(("dynamics", "aba_parts", friction, method), lambda: _aba_parts(robot, friction, method))


def _aba_parts(robot, friction, method):
    opts = {"friction": friction} if method == "auto" else {"friction": friction, "method": method}
    robot.function("aba_derivatives", **opts)                 # builds it (cached) and records the choice
    T = terms(robot)
    chosen = T.chosen.get(("aba_derivatives", friction, method))
    if chosen == "analytic":
        parts = T.analytic_aba_parts(friction)
    elif chosen == "ad" and robot.multi_dof:
        parts = T.tangent_aba_parts(friction)
    else:
        return None
    names, args = T.s.inputs(*_ABA_IN)
    return ca.Function(f"{robot.name}_aba_parts", args, ca.cse(list(parts)), names, ["X_q", "X_qd", "Minv"])


# ----------------------------------------------------------------------------
# symbolic (SymPy), for small arms


def symbolic(robot, what, friction=True, numeric=False):
    """``"rnea"``: ``(dtau_dq, dtau_dqd, M)`` as SymPy matrices in ``robot.q, robot.qd, robot.qdd``;
    ``"Minv"``: ``M^-1(q)`` by the recursion (exact, unsimplified; sizeable beyond 3 joints)."""
    import sympy as sp
    chain = robot.chain(numeric)
    tree = _tree_sympy(robot, numeric, chain)
    E = tree.E
    q, qd, qdd = list(robot.q), list(robot.qd), list(robot.qdd)
    if what == "Minv":
        return sp.Matrix(minverse(tree, q, fr.reflected_inertia(chain)))
    if what != "rnea":
        raise ValueError(f"unknown derivative {what!r}; pick rnea or Minv")
    _, dq, dv, M = rnea_derivatives(tree, q, qd, qdd)
    if friction:
        dv = _plus_diagonal(dv, viscous(chain), E)
    dv = fr.add_entries(E, dv, fr.armature_bias_jacobian(chain, qd))
    return sp.Matrix(dq), sp.Matrix(dv), sp.Matrix(_plus_diagonal(M, fr.reflected_inertia(chain), E))


__all__ = ["aba_parts", "minv_products", "Differentiation", "InverseMethod", "DerivativeTerms", "terms", "viscous", "symbolic", "RNEA_OUTPUTS", "ABA_OUTPUTS"]
