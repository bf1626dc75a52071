"""The dynamics the trajectory optimiser evaluates, with their exported derivatives.

The transcription (:mod:`.planner`) imposes the dynamics as inverse dynamics at every RK4 stage point,
``tau(q, qd, qdd) = tau_k``, so the NLP needs three point functions:

* ``tau(q, qd, qdd)``, symkin's inverse dynamics (friction unless ``friction=False``);
* its Jacobian, the exported ``rnea_derivatives(q, qd, qdd) = (dtau/dq, dtau/dqd, M)`` -- what CasADi
  uses for every first derivative of the NLP (constraint Jacobian, Lagrangian gradient);
* ``hess(q, qd, qdd, lam)``: the Hessian of ``lam^T tau`` in ``(q, qd, qdd)`` (``3n x 3n``), by CasADi's
  algorithmic differentiation of the SX recursion, for IPOPT's exact Newton steps.

With ``backend="c"`` the three are C, compiled once into the cache (:mod:`symkin.toolchain`; the
Jacobian under the name ``jac_<tau>``, where CasADi's external loader looks for it); with
``backend="casadi"`` they run in CasADi's SX virtual machine (no compiler needed; slower).
"""
from __future__ import annotations

import casadi as ca

from ..choices import Runtime


def _sx_functions(robot, friction):
    """``tau``, ``jac_<tau>`` (inputs ``q, qd, qdd`` and the nominal output) and the Hessian function, SX."""
    tau = robot.function("tau", friction=friction)
    rnead = robot.function("rnea_derivatives", friction=friction)
    n = robot.n
    q, qd, qdd, out, lam = (ca.SX.sym(k, n) for k in ("q", "qd", "qdd", "out_tau", "lam"))
    jac = ca.Function(f"jac_{tau.name()}", [q, qd, qdd, out], list(rnead(q, qd, qdd)),
                      ["q", "qd", "qdd", "out_tau"], ["jac_tau_q", "jac_tau_qd", "jac_tau_qdd"])
    H, _ = ca.hessian(ca.dot(lam, tau(q, qd, qdd)), ca.vertcat(q, qd, qdd))
    hess = ca.Function(f"{tau.name()}_hess", [q, qd, qdd, lam], [ca.cse(H)], ["q", "qd", "qdd", "lam"], ["hess"])
    return tau, jac, hess


def point_functions(robot, friction=True, backend="auto"):
    """``(tau, hess, backend_used)``: ``tau(q, qd, qdd)`` callable on MX whose derivatives CasADi takes
    from ``rnea_derivatives``, and ``hess(q, qd, qdd, lam)`` (cached on the robot)."""
    backend = Runtime.parse(backend)
    key = ("codegen", "plan_point_functions", bool(friction), backend.value)

    def compute():
        tau, jac, hess = _sx_functions(robot, friction)
        out = None
        if backend is not Runtime.CASADI:
            from .. import toolchain as compiled
            try:
                tag = f"{robot.name}_plan_{'friction' if friction else 'rigid'}"
                ext = compiled.compiled_functions([tau, jac, hess], tag)
                out = (ext[0], ext[2], Runtime.C)
            except (RuntimeError, OSError):
                if backend is Runtime.C:
                    raise
        if out is None:
            n = robot.n
            q, qd, qdd = (ca.MX.sym(k, n) for k in ("q", "qd", "qdd"))
            J = ca.Function(jac.name(), [q, qd, qdd, ca.MX.sym("out_tau", n)], jac(q, qd, qdd, ca.MX(n, 1)),
                            jac.name_in(), jac.name_out())
            f = ca.Function(tau.name(), [q, qd, qdd], [tau(q, qd, qdd)], ["q", "qd", "qdd"], ["tau"],
                            {"custom_jacobian": J, "jac_penalty": 0, "enable_forward": False,
                             "enable_reverse": False, "enable_fd": False})
            out = (f, hess, Runtime.CASADI)
        return out
    return robot.memo.get(key, compute)
