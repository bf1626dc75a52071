"""The closed-loop sections of ``symkin derive`` (the ``--loops`` flag): the closure equations
``phi(q) = 0`` (a four-bar's in Freudenstein's form), the constraint Jacobian ``Phi_q``, the equations
of motion with the constraint forces, the null-space map ``S`` and the reduced mass matrix
``M_r = S^T M S`` (small mechanisms), and the statics by virtual work ``tau_a = S^T J^T F``."""
from __future__ import annotations

import sympy as sp

from ..constraints.reduced import adjugate_null_space, reduced_numerator
from . import sections
from .document import Equation, Heading, Math, Para

sections.add_group("loops", "the closed loops and contacts: closure equations, Phi_q, reduced dynamics, statics")

#: the reduced model is printed symbolically up to this many joints (Phi_d^-1 grows fast)
MAX_REDUCED_JOINTS = 4


def _active(d):
    return bool(d.robot.constraints)


def freudenstein(robot):
    """``(a, b, c, d)`` when the robot is a four-bar written as the built-in is (three parallel revolute
    DH joints, the tool held on a ground point on the x axis in the plane), else ``None``."""
    js = robot.joints
    if len(js) != 3 or len(robot.constraints) != 1 or robot.convention.value != "dh":
        return None
    c = robot.constraints[0]
    if not (c.type == "point" and c.a == "tool" and c.b is None and c.axes == (0, 1)):
        return None
    if any(j.type.value != "revolute" or j.table.get("alpha") != 0 or j.table.get("d") != 0
           or j.table.get("theta") != 0 for j in js) or robot.tool != sp.eye(4) or robot.base != sp.eye(4):
        return None
    off = c.a_offset
    if off != sp.eye(4) or c.b_offset[1, 3] != 0 or c.b_offset[2, 3] != 0:
        return None
    return js[0].table["a"], js[1].table["a"], js[2].table["a"], c.b_offset[0, 3]


def build_closure(d):
    if not _active(d):
        return
    r = d.robot
    d.heading("Closed loops")
    d.add(Para(["The constraints: " + "; ".join(c.describe() for c in r.constraints) + ". Their rows "
                + ", ".join(r.constraint_rows) + " make the closure equations ", Math("φ(q) = 0", r"\phi(q) = 0"),
                " (positions in world axes; a pose's rotation rows are ", Math("R_b vee(skew(R_bᵀ R_a))", r"R_b\,(R_b^T R_a)^\vee"),
                "):"]))
    phi = d.shown("phi", lambda: r.constraint_residual(numeric=d.o.numeric))
    d.matrix("phi", Math("φ(q)", r"\phi(q)"), phi, name="φ")
    four = freudenstein(r)
    if four is not None:
        a, b, c, dd = (d.value(x) for x in four)
        q1, q2, q3 = r.q
        K1, K2, K3 = dd / a, dd / c, (a ** 2 - b ** 2 + c ** 2 + dd ** 2) / (2 * a * c)
        t2, t4 = sp.Symbol("θ_2", real=True), sp.Symbol("θ_4", real=True)
        d.add(Para(["In Freudenstein's form (a four-bar: crank ", Math("θ_2 = q_1", r"\theta_2 = q_1"),
                    ", rocker ", Math("θ_4 = q_1 + q_2 + q_3 − π", r"\theta_4 = q_1 + q_2 + q_3 - \pi"),
                    " from the ground pivot (d, 0) to the coupler pin):"]))
        d.add(Equation(Math("K_1 cos θ_4 − K_2 cos θ_2 + K_3", r"K_1 \cos\theta_4 - K_2\cos\theta_2 + K_3"),
                       sp.cos(t2 - t4), key="freudenstein"))
        d.add(Equation(Math("K_1", "K_1"), K1), Equation(Math("K_2", "K_2"), K2), Equation(Math("K_3", "K_3"), K3))


def build_Phi(d):
    if not _active(d):
        return
    r = d.robot
    d.add(Heading("Constraint Jacobian", 3))
    d.add(Para(["Along the constrained motion ", Math("Φ_q q̇ = 0", r"\Phi_q \dot q = 0"), " and ",
                Math("Φ_q q̈ = γ = −(d(Φ_q q̇)/dq) q̇", r"\Phi_q \ddot q = \gamma = -\frac{\partial(\Phi_q\dot q)}{\partial q}\dot q"),
                ":"]))
    Phi = d.shown("Phi_q", lambda: r.constraint_jacobian(numeric=d.o.numeric))
    d.matrix("Phi_q", Math("Φ_q", r"\Phi_q"), Phi, name="Φ")


def build_reduced(d):
    if not _active(d):
        return
    r = d.robot
    ind = r.independent_coordinates()
    d.add(Heading("Equations of motion of the closed mechanism", 3))
    d.add(Para(["With the constraint forces λ (one per row): ",
                Math("M(q) q̈ + C(q, q̇) q̇ + g(q) + τ_f = τ + Φ_qᵀ λ,   Φ_q q̈ = γ",
                     r"M(q)\ddot q + C(q,\dot q)\dot q + g(q) + \tau_f = \tau + \Phi_q^T\lambda,\quad \Phi_q\ddot q = \gamma"),
                ". In the independent coordinates (" + ", ".join(ind) + "), ",
                Math("q̇ = S q̇_i", r"\dot q = S\,\dot q_i"), " with ",
                Math("S = [I; −Φ_d⁻¹ Φ_i]", r"S = \begin{bmatrix} I \\ -\Phi_d^{-1}\Phi_i \end{bmatrix}"),
                ", and ", Math("M_r q̈_i + h_r = τ_i", r"M_r \ddot q_i + h_r = \tau_i"), ", ",
                Math("M_r = Sᵀ M S", r"M_r = S^T M S"), ", ", Math("h_r = Sᵀ (h + M σ)", r"h_r = S^T (h + M\sigma)"),
                " (σ: the acceleration with ", Math("q̈_i = 0", r"\ddot q_i = 0"), ")."]))
    if r.n > MAX_REDUCED_JOINTS:
        d.add(Para([f"{r.name} has {r.n} joints: S and M_r are in the generated code "
                    f"(robot.function(\"null_space\"), \"M_reduced\", \"h_reduced\", \"tau_actuated\")."]))
        return
    det, N = d.memo(("loops", "S"), lambda: adjugate_null_space(r, d.o.numeric))
    d.add(Para(["with ", Math("Δ = det Φ_d", r"\Delta = \det\Phi_d"), " (the dependent columns of ",
                Math("Φ_q", r"\Phi_q"), "; Δ = 0 is a singularity of the closed mechanism):"]))
    d.add(Equation(Math("Δ", r"\Delta"), det, key="det_Phi_d"))
    d.matrix("S", Math("Δ S", r"\Delta\, S"), N, name="ΔS")
    Mr = reduced_numerator(r, d.o.numeric)
    d.matrix("M_r", Math("Δ² M_r", r"\Delta^2 M_r"), Mr, name="Δ²M_r", symmetric=True)


def build_statics(d):
    if not _active(d):
        return
    d.add(Heading("Statics by virtual work", 3))
    d.add(Para(["A wrench F on a frame with Jacobian J does the virtual work ",
                Math("Fᵀ J δq = Fᵀ J S δq_i", r"F^T J\,\delta q = F^T J S\,\delta q_i"),
                "; the actuator torques that balance it through the loops are ",
                Math("τ_a = Sᵀ Jᵀ F", r"\tau_a = S^T J^T F"),
                " (symkin eval ROBOT statics_actuated --wrench ... --link FRAME)."]))


sections.register(sections.Section("closure", "the closure equations", build_closure, "loops"))
sections.register(sections.Section("Phi", "the constraint Jacobian", build_Phi, "loops", aliases=("Phi_q",)))
sections.register(sections.Section("reduced", "the reduced equations of motion", build_reduced, "loops"))
sections.register(sections.Section("statics_loops", "the statics by virtual work", build_statics, "loops"))
