"""The CasADi builders of the constraint quantities (registered in :mod:`symkin.quantities`):
``constraint`` (phi), ``constraint_jacobian`` (Phi_q), ``constraint_bias`` (gamma), the constrained
forward dynamics (``qdd`` of a constrained robot, :func:`constrained_qdd`) and its ``constraint_forces``
(lambda), the null-space map ``null_space`` (S), the reduced model ``M_reduced`` / ``h_reduced`` and
``tau_actuated``, the inverse dynamics of a parallel robot.

The equations (docs/constraints.md)::

    M(q) qdd + h(q, qd) = tau + Phi_q^T lambda,        Phi_q qdd = gamma - 2 alpha Phi_q qd - beta^2 phi

with ``h = C qd + g (+ friction)`` and Baumgarte's stabilisation ``alpha, beta`` (default 0: the exact
constrained acceleration). Solved by the Schur complement (:func:`symkin.ldl.kkt_solve`):
``a = M^-1 (tau - h)``, ``(Phi M^-1 Phi^T) lambda = gamma_s - Phi a``, ``qdd = a + M^-1 Phi^T lambda``,
on one ``L D L^T`` of ``M`` eliminated leaves first (no fill-in over the tree: the legs of a
quadruped stay decoupled but for the base).
With the independent coordinates ``i`` and the dependent ones ``d`` (``Phi_d`` square and regular)::

    qd = S qd_i,   S = [I; -Phi_d^-1 Phi_i],   qdd = S qdd_i + sigma,   sigma_d = Phi_d^-1 gamma,
    M_r = S^T M S,   h_r = S^T (h + M sigma),   M_r qdd_i + h_r = tau_i (the actuators on i).
"""
from __future__ import annotations

import casadi as ca

from ..dynamics import builders as dyn
from ..dynamics import recursive as rb
from ..kinematics.sx import chain_sx, make
from ..ldl import elimination_order, kkt_solve
from ..quantities import builder, variant
from .kinematics import constraint_terms, prepare


def _terms(robot, with_bias=True):
    """``(phi, Phi_q, gamma)`` (SX); ``gamma`` of the point and pose rows by the recursive bias
    accelerations (:func:`_frame_bias_rows`), of the joint rows by differentiation."""
    key = ("functions", "constraint_terms", bool(with_bias))

    def compute():
        if not robot.constraints:
            raise ValueError(f"{robot.name} has no constraints (closed loops or contacts)")
        chain, s = chain_sx(robot)
        prepared = prepare(robot, chain.E, s.param_map)
        joint_rows = with_bias and any(c.type == "joint" for c in robot.constraints)
        phi, Phi, gamma_ad = constraint_terms(robot, chain, s.q, s.qd, prepared, joint_rows)
        gamma = None
        if with_bias:
            rows = _frame_bias_rows(robot, chain, s, prepared)
            gamma = ca.vertcat(*[gamma_ad[k] if g is None else g for k, g in enumerate(rows)])
        return phi, Phi, gamma
    return robot.memo.get(key, compute)


def _frame_bias_rows(robot, chain, s, prepared):
    """``gamma`` of every constraint row (``None`` for joint rows): ``-(J_dot qd)`` of the relative
    motion, from the bodies' velocities and bias accelerations (:func:`symkin.dynamics.recursive.
    bias_accelerations`, the forward pass of RNEA): the classical acceleration of a point ``p`` of a
    body, ``R (a + alpha x p + w x (v + w x p))``, and the angular one ``R alpha`` (world axes)."""
    from .. import kinematics as kin
    E = chain.E
    F = dyn._fast(robot)
    acc = rb.bias_accelerations(F.tree, F.q, F.qd, kin=F.kin)
    _, link_frames = kin.body_poses(chain, s.q)

    def motion(frame, offset):
        """(classical acceleration of the point, angular acceleration), world axes, of frame * offset."""
        b, off = chain.frame(frame)
        if b < 0:
            return E.zeros(3, 1), E.zeros(3, 1)
        P = chain.post[b]
        T_link = link_frames[b]
        R = T_link[0:3, 0:3] @ P[0:3, 0:3].T                  # the moving joint frame in the world
        local = P @ off @ offset                               # the point in the moving joint frame
        p = local[0:3, 3]
        v, w = F.kin.v[b]
        a, alpha = acc[b]
        lin = a + E.cross(alpha, p) + E.cross(w, v + E.cross(w, p))
        return R @ lin, R @ alpha
    out = []
    for c, a_off, b_off, _ in prepared:
        if c.type == "joint":
            out += [None] * c.rows
            continue
        la, wa = motion(c.a, a_off)
        if c.b is not None:
            lb, wb = motion(c.b, b_off)
            la, wa = la - lb, wa - wb
        for k in c.axes:
            out.append(-(la[k, 0] if k < 3 else wa[k - 3, 0]))
    return out


@builder("constraint", inputs=("q",), kind="vector", kinematic=True,
         summary="phi(q): the constraint residual (closed loops, contacts), zero when the loops are closed")
def _phi(robot, chain, s):
    return make("constraint", robot, s, ("q",), _terms(robot, False)[0], "phi")


@builder("constraint_jacobian", inputs=("q",), kind="matrix", kinematic=True,
         summary="Phi_q(q): the m x n constraint Jacobian (Phi_q qd = 0 along the constrained motion)")
def _Phi(robot, chain, s):
    return make("constraint_jacobian", robot, s, ("q",), _terms(robot, False)[1], "Phi_q")


@builder("constraint_bias", inputs=("q", "qd"), kind="vector", kinematic=True,
         summary="gamma(q, qd) = -d(Phi_q qd)/dq qd: the acceleration bias, Phi_q qdd = gamma")
def _gamma(robot, chain, s):
    return make("constraint_bias", robot, s, ("q", "qd"), _terms(robot)[2], "gamma")


def _col(x):
    return ca.vertcat(*x)


def _bias(robot, qdd, friction):
    """``M qdd + h`` (``qdd = 0``: ``h = C qd + g + friction``) as an SX column, gravity compensation included."""
    F = dyn._fast(robot)
    chain, s = chain_sx(robot)
    out = _col(dyn.inverse_dynamics(F.tree, F.q, F.qd, qdd, friction, kin=F.kin))
    return dyn._plus_gravcomp(robot, chain, s, out)


def constrained(robot, s, friction=True, baumgarte=(0.0, 0.0)):
    """``(qdd, lambda)`` (SX, of the inputs ``s.q, s.qd, s.tau``) of the constrained forward dynamics (see
    the module docstring); built once per robot and options (``qdd`` and ``constraint_forces`` share it)."""
    alpha, beta = (float(x) for x in baumgarte)
    key = ("functions", "constrained", bool(friction), alpha, beta)
    return robot.memo.get(key, lambda: _constrained(robot, s, [s.tau[i] for i in range(robot.n)], friction, alpha,
                                                     beta))


def _constrained(robot, s, tau, friction, alpha, beta):
    F = dyn._fast(robot)
    n = robot.n
    phi, Phi, gamma = _terms(robot)
    if alpha:
        gamma = gamma - 2 * alpha * (Phi @ s.qd)
    if beta:
        gamma = gamma - beta ** 2 * phi
    h = _bias(robot, [0] * n, friction)
    m = Phi.shape[0]
    M = F.M
    x, lam = kkt_solve(M, [[Phi[k, i] for i in range(n)] for k in range(m)], [tau[i] - h[i] for i in range(n)],
                       [gamma[k] for k in range(m)], order=elimination_order(n, F.tree.chain.parent))
    qdd, lam = _col(x), _col(lam)
    return qdd, lam


@variant("qdd", when=lambda robot: bool(robot.constraints))
def constrained_qdd(robot, chain, s, friction=True, method="rnea", baumgarte=(0.0, 0.0)):
    """``qdd(q, qd, tau)`` of a constrained robot (what ``robot.function("qdd")`` gives for one; the
    ``method`` is checked, the KKT solve is the one way)."""
    dyn.Method.parse(method)
    qdd, _ = constrained(robot, s, friction, baumgarte)
    return make("qdd", robot, s, ("q", "qd", "tau"), ca.cse(qdd), "qdd")


@builder("constraint_forces", inputs=("q", "qd", "tau"), kind="vector", options=("friction", "baumgarte"),
         summary="lambda(q, qd, tau): the constraint forces (M qdd + h = tau + Phi_q^T lambda), per constraint row")
def _lambda(robot, chain, s, friction=True, baumgarte=(0.0, 0.0)):
    _, lam = constrained(robot, s, friction, baumgarte)
    return make("constraint_forces", robot, s, ("q", "qd", "tau"), ca.cse(lam), "lambda")


def _reduction(robot):
    """``(S, sigma, ind)``: the null-space map, the acceleration offset and the independent coordinates."""
    from .coordinates import independent_coordinates
    _, Phi, gamma = _terms(robot)
    ind, dep = independent_coordinates(robot)
    n = robot.n
    Pd, Pi = Phi[:, dep], Phi[:, ind]
    X = ca.solve(Pd, ca.horzcat(-Pi, gamma))
    S = ca.SX.zeros(n, len(ind))
    sigma = ca.SX.zeros(n, 1)
    for r, k in enumerate(ind):
        S[k, r] = 1
    for r, k in enumerate(dep):
        S[k, :] = X[r, 0:len(ind)]
        sigma[k] = X[r, len(ind)]
    return S, sigma, ind


@builder("null_space", inputs=("q",), kind="matrix", kinematic=True,
         summary="S(q): qd = S qd_i, the n x n_i map from the independent (actuated) velocities")
def _S(robot, chain, s):
    S, _, _ = _reduction(robot)
    return make("null_space", robot, s, ("q",), S, "S")


@builder("M_reduced", inputs=("q",), kind="matrix",
         summary="M_r(q) = S^T M S: the mass matrix in the independent coordinates")
def _Mr(robot, chain, s):
    S, _, _ = _reduction(robot)
    M = dyn._mat(dyn._fast(robot).M)
    return make("M_reduced", robot, s, ("q",), ca.cse(S.T @ M @ S), "M_r")


@builder("h_reduced", inputs=("q", "qd"), kind="vector", options=("friction",),
         summary="h_r(q, qd) = S^T (h + M sigma): the bias of the reduced model, M_r qdd_i + h_r = tau_i")
def _hr(robot, chain, s, friction=True):
    F = dyn._fast(robot)
    S, sigma, _ = _reduction(robot)
    M = dyn._mat(F.M)
    h = _bias(robot, [0] * robot.n, friction)
    return make("h_reduced", robot, s, ("q", "qd"), ca.cse(S.T @ (h + M @ sigma)), "h_r")


@builder("tau_actuated", inputs=("q", "qd", "qdd"), kind="vector", options=("friction",),
         summary="tau_a = S^T (M qdd + h): the actuator torques of a parallel robot for a motion (q, qd, qdd)")
def _tau_a(robot, chain, s, friction=True):
    S, _, _ = _reduction(robot)
    tau = _bias(robot, [s.qdd[i] for i in range(robot.n)], friction)
    return make("tau_actuated", robot, s, ("q", "qd", "qdd"), ca.cse(S.T @ tau), "tau_a")


@builder("statics_actuated", inputs=("q", "wrench"), kind="vector", options=("frame", "link"), kinematic=True,
         exportable=False,
         summary="tau_a = S^T J^T F: the actuator torques that balance a wrench F on the tool through the closed loops (virtual work)")
def _statics_a(robot, chain, s, frame="base", link=None):
    from .. import kinematics as kin
    from ..quantities import link_suffix
    frame = kin.Frame.parse(frame)
    S, _, _ = _reduction(robot)
    F = ca.SX.sym("F", 6)
    J = kin.jacobian(chain, s.q, frame, link)
    names, args = s.inputs("q")
    names.insert(1, "F")
    args.insert(1, F)
    return ca.Function(f"{robot.name}_statics_actuated_{frame.value}" + link_suffix(robot, link), args,
                       [S.T @ (J.T @ F)], names, ["tau_a"])


#: the quantities that exist only for a robot with constraints (closed loops or contacts)
CONSTRAINT_QUANTITIES = ("constraint", "constraint_jacobian", "constraint_bias", "constraint_forces", "null_space",
                         "M_reduced", "h_reduced", "tau_actuated", "statics_actuated")
