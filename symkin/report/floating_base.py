"""``symkin derive`` of a floating-base robot: the base as a free-flyer, the limbs relative to it.

A free-flyer base has ``q = [x, y, z, qx, qy, qz, qw, q_1 ... q_n]`` (position and unit quaternion of
the base in the world, Pinocchio's order) and ``v = [v; ω; q̇_1 ... q̇_n]`` with ``[v; ω]`` the base's
velocity in its own frame (docs/conventions.md). The document prints:

* the base pose ``T_world^base = [R(q_b) p_b; 0 1]`` with ``R`` from the quaternion;
* the kinematics of the limbs relative to the base -- the sections of a fixed-base robot (joint table,
  ``A_i``, ``T_0^f`` of every tool frame, ``J_f`` in the base frame, ``det J``) on the robot with its
  free-flyer removed (:func:`symkin.floating.fixed_base`), within the same budgets -- and how the world
  quantities follow from them: ``T_world^f = T_world^base T_0^f`` and the Jacobian in the frame at
  ``f`` with world axes (``--frame base``, Pinocchio's ``LOCAL_WORLD_ALIGNED``)
  ``J_f^world = diag(R, R) [I  −[p_f]×  J_v,f ; 0  I  J_ω,f]``;
* ``M(q)`` (nv x nv, independent of the base pose) in its blocks: ``M_bb`` (6 x 6, the composite
  inertia of the whole robot in the base frame), the coupling ``M_bj`` (6 x n) and ``M_jj`` (n x n,
  the fixed-base joint-space inertia of the limbs), through the same printing pipeline and budget.

``C``, ``g`` and the equations of motion of a floating base depend on the base orientation and
velocity through the quaternion; they are not printed (the generated code has them).
"""
from __future__ import annotations

import sympy as sp

from .. import floating
from ..errors import UserError
from ..joints import Q_LABELS
from ..printing.numbers import clean
from . import sections as registry
from .derivation import Derivation, Options, Result
from .document import Equation, Math, Para, Table

#: the printed symbols of the base configuration (x, y, z, qx, qy, qz, qw)
BASE_NAMES = ("x_b", "y_b", "z_b", "q_x", "q_y", "q_z", "q_w")
#: sections not derived on a floating base (they need the base orientation and velocity)
NOT_PRINTED = ("C", "g", "eom")
#: groups refused on a floating base, with the reason
REFUSED = {"ik": "the closed-form IK is for fixed-base chains (symkin.ik solves a floating robot numerically)",
           "base_parameters": "the base parameters of a floating robot are numeric (symkin identify, "
                              "robot.base_parameters())",
           "steps": "the worked Euler-Lagrange steps are for fixed-base robots",
           "loops": "closed loops on a floating base are not modelled"}


def unsupported(robot) -> str | None:
    """Why ``symkin derive`` cannot print ``robot`` (``None`` when it can): a floating base is printed
    when it is the only multi-DoF joint; a spherical or planar joint is not."""
    if not robot.multi_dof:
        return None
    j = next(j for j in robot.joints if j.multi_dof)
    if not robot.floating or any(k.multi_dof for k in robot.joints[1:]):
        k = j if not robot.floating else next(k for k in robot.joints[1:] if k.multi_dof)
        return (f"{robot.name} has a {k.type.value} joint {k.name!r} (q: {', '.join(Q_LABELS[k.type])}); symkin derive "
                f"prints a free-flyer base on limbs of 1-DoF joints, not {k.type.value} joints: evaluate or export "
                f"its quantities (symkin eval, symkin export; robot.mass_matrix() in Python), docs/conventions.md")
    if len(robot.joints) == 1:
        return (f"{robot.name} is one rigid body on the free-flyer {j.name!r} (no limbs): symkin derive prints limbs "
                f"of 1-DoF joints relative to a floating base; evaluate or export its quantities (symkin eval, "
                f"symkin export)")
    if robot.joints[0].post != sp.eye(4):
        return f"{robot.name}: the free-flyer {j.name!r} has a constant transform after its motion; not printed"
    if robot.constraints:
        return f"{robot.name}: closed loops or contacts on a floating base are not printed"
    return None


def base_symbols():
    return [sp.Symbol(n, real=True) for n in BASE_NAMES]


def base_rotation(qx, qy, qz, qw):
    """``R`` of the unit quaternion ``(qx, qy, qz, qw)`` (the form Eigen and Pinocchio use)."""
    return sp.Matrix([[1 - 2 * (qy ** 2 + qz ** 2), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
                      [2 * (qx * qy + qz * qw), 1 - 2 * (qx ** 2 + qz ** 2), 2 * (qy * qz - qx * qw)],
                      [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx ** 2 + qy ** 2)]])


class FloatingDerivation(Derivation):
    """The derivation of a floating-base robot: the document of its limbs on a fixed base
    (:class:`~symkin.report.derivation.Derivation` of :func:`symkin.floating.fixed_base`) with the
    base's sections added and ``M`` replaced by the floating one."""

    def __init__(self, robot, options: Options | None = None):
        self.floating_robot = robot
        super().__init__(floating.fixed_base(robot), options)
        self.root = robot.joints[0]
        self.doc.title = f"{robot.name}: symbolic kinematics and dynamics on a floating base"
        self.doc.data.update(floating=True, nq=robot.nq, nv=robot.nv, base_symbols=list(BASE_NAMES))

    # -- which sections ------------------------------------------------------------
    def sections(self, requested):
        for name in requested:
            for s in registry.resolve([name]):
                if s.group in REFUSED:
                    raise UserError(f"--section {name}: not for a floating-base robot: {REFUSED[s.group]}")
        chosen = [s for s in registry.resolve(requested) if s.group not in REFUSED]
        out = []
        for s in chosen:
            build = {"T": _with(s.build, build_world_pose), "J": _with(s.build, build_world_jacobian),
                     "det": _with(s.build, None, "The singular configurations of the limbs relative to the base:"),
                     "inertia": _with(s.build, build_base_inertia), "M": build_M,
                     "friction": _with(s.build, build_base_friction)}.get(s.name, s.build)
            if s.name in NOT_PRINTED:
                build = build_not_printed
            if s.group == "dynamics":
                build = _with(dynamics_heading, build)
            out.append(registry.Section(s.name, s.title, build, s.group, s.aliases, s.default))
        return out

    # -- header --------------------------------------------------------------------
    def header(self):
        r, fr = self.robot, self.floating_robot
        base = r.base_link or "base"
        self.add(Para([f"A floating base: the free-flyer {self.root.name!r} moves the base body {base!r} "
                       f"(nq = {fr.nq}, nv = {fr.nv}). The configuration ",
                       Math("q = [x_b, y_b, z_b, q_x, q_y, q_z, q_w, q_1 … q_n]",
                            r"q = [x_b, y_b, z_b, q_x, q_y, q_z, q_w, q_1 \dots q_n]"),
                       ": the position of the base in the world and its orientation as a unit quaternion, "
                       "w last (Pinocchio's order; MuJoCo's free joint puts w first). The velocity ",
                       Math("v = [v_b; ω_b; q̇_1 … q̇_n]", r"v = [v_b; \omega_b; \dot q_1 \dots \dot q_n]"),
                       " has nv entries: ", Math("v_b, ω_b", r"v_b, \omega_b"),
                       " are the linear and angular velocity of the base in its own frame (MuJoCo gives the "
                       "linear velocity in the world frame), and q integrates on the group "
                       "(robot.integrate(q, v)), not as q + v."]))
        qx, qy, qz, qw = base_symbols()[3:]
        R = base_rotation(qx, qy, qz, qw)
        self.heading("Base pose")
        pre = self.root.pre
        T = sp.Matrix(sp.BlockMatrix([[R, sp.Matrix(base_symbols()[:3])], [sp.zeros(1, 3), sp.ones(1, 1)]]))
        self.doc.data["quantities"]["R_base"] = R
        self.doc.data["quantities"]["T_world_base"] = T if pre == sp.eye(4) else pre * T
        self.add(Para(["The rotation of the unit quaternion (", Math("q_x² + q_y² + q_z² + q_w² = 1",
                                                                    "q_x^2 + q_y^2 + q_z^2 + q_w^2 = 1"), "):"]))
        self.add(Equation(Math("R(q_b)", "R(q_b)"), R, key="R_base"))
        if pre != sp.eye(4):
            self.add(Para(["The free-flyer moves from a constant frame of the world:"]),
                     Equation(Math("T_world^base", r"T_{\mathrm{world}}^{\mathrm{base}}"),
                              [Math("T_0 [R p_b; 0 1]", r"T_0 \begin{bmatrix} R & p_b \\ 0 & 1\end{bmatrix}"),
                               clean(self.value(pre)) * T], key="T_world_base"))
        else:
            self.add(Equation(Math("T_world^base", r"T_{\mathrm{world}}^{\mathrm{base}}"), T, key="T_world_base"))
        self.add(Para(["Below, the limbs relative to the base: their base frame (index 0) is the frame of ",
                       f"{base!r}, and q_1 … q_n are the joint variables."]))
        super().header()


def _with(first, then, before=None):
    def build(d):
        if before is not None:
            d.add(Para([before]))
        first(d)
        if then is not None:
            then(d)
    return build


def _frames(d):
    return list(d.robot.tips)


def build_world_pose(d):
    d.add(Para(["In the world, every frame f follows through the base pose: ",
                Math("T_world^f(q) = T_world^base(q_b) T_0^f(q_1 … q_n)",
                     r"T_{\mathrm{world}}^{f}(q) = T_{\mathrm{world}}^{\mathrm{base}}(q_b)\,T_0^{f}(q_1 \dots q_n)"),
                ", for f = " + ", ".join(_frames(d)) + "."]))


def build_world_jacobian(d):
    d.add(Para(["With the base free, the Jacobian of frame f (origin velocity and angular velocity, world axes: "
                "--frame base, Pinocchio's LOCAL_WORLD_ALIGNED) has the base's six columns first: ",
                Math("J_f^world = diag(R, R) [I  −[p_f]×  J_v,f ; 0  I  J_ω,f]",
                     r"J_f^{\mathrm{world}} = \begin{bmatrix} R & 0 \\ 0 & R \end{bmatrix}"
                     r"\begin{bmatrix} I & -[p_f]_\times & J_{v,f} \\ 0 & I & J_{\omega,f} \end{bmatrix}"),
                ", where R = R(q_b) is the base rotation above, ", Math("p_f", "p_f"),
                " the position of f in the base frame (the last column of ", Math("T_0^f", "T_0^f"), "), ",
                Math("[p]×", r"[p]_\times"), " its cross-product matrix and ", Math("J_v,f, J_ω,f",
                                                                                 r"J_{v,f}, J_{\omega,f}"),
                " the rows of the base-frame Jacobian above. In the world frame (--frame space) and in f's own "
                "frame (--frame body) symkin eval and export give it too."]))


def build_base_inertia(d):
    L = d.root.link
    if L.mass == 0 and all(x == 0 for x in L.inertia):
        d.add(Para([f"The base body {d.robot.base_link or 'base'!r} has no mass."]))
        return
    I = L.inertia
    d.add(Para([f"The base body {d.robot.base_link or 'base'!r} (moved by the free-flyer):"]),
          Table(["body", Math("m", "m"), Math("r_c", "r_c"), Math("I_xx, I_yy, I_zz", r"I_{xx},\ I_{yy},\ I_{zz}"),
                 Math("I_xy, I_xz, I_yz", r"I_{xy},\ I_{xz},\ I_{yz}")],
                [["base", clean(d.value(L.mass)), clean(d.value(L.com.T)),
                  clean(d.value(sp.Matrix([I[0, 0], I[1, 1], I[2, 2]]).T)),
                  clean(d.value(sp.Matrix([I[0, 1], I[0, 2], I[1, 2]]).T))]]))


def floating_mass_matrix(d):
    """``M(q)`` of the floating robot (nv x nv) in the limbs' joint symbols (it has no base pose in it)."""
    fr = d.floating_robot
    M = fr.mass_matrix(numeric=d.o.numeric)
    q_float = list(fr.q)[7:]
    q_fixed = list(d.robot.q)
    base_q = set(list(fr.q)[:7])
    if any(s in base_q for s in M.free_symbols):
        raise AssertionError("M of a free-flyer depends on the base pose")      # never: velocities in the body frame
    return M.xreplace(dict(zip(q_float, q_fixed)))


def _root_motor(d) -> list:
    """The sentence on the free-flyer's own motor inertia (MJCF: a free joint's ``armature``), if any."""
    j = d.floating_robot.joints[0]
    a = clean(d.value(j.gear_ratio ** 2 * j.motor_inertia))
    if a == 0:
        return []
    a = f"{float(a):g}" if a.is_number else str(a)
    return [f" M_bb also holds the motor inertia {a} of the free-flyer {j.name!r} on its diagonal (the kinetic "
            "energy of the base velocity it adds; its velocity product, in h, is in the generated code)."]


def build_M(d):
    from .dynamic_sections import _fallback
    n = d.robot.n
    M = d.shown("M", lambda: floating_mass_matrix(d), group=True)
    sep = ","

    def el(r0, c0):
        return lambda i, j: Math(f"M_{r0 + i + 1}{sep}{c0 + j + 1}", "M_{%d%s%d}" % (r0 + i + 1, sep, c0 + j + 1))
    d.add(Para(["On the floating base, M(q) is nv × nv (", str(6 + n), " × ", str(6 + n),
                ") and does not depend on the base pose (the base velocity is in the base frame). In blocks, ",
                Math("M = [M_bb M_bj; M_bjᵀ M_jj]",
                     r"M = \begin{bmatrix} M_{bb} & M_{bj} \\ M_{bj}^T & M_{jj} \end{bmatrix}"),
                ": ", Math("M_bb", "M_{bb}"), " (6 × 6) is the composite inertia of the whole robot in the base "
                "frame ([v; ω] order: the total mass times I in the top-left block), ", Math("M_bj", "M_{bj}"),
                f" (6 × {n}) couples the base and the joints, and ", Math("M_jj", "M_{jj}"),
                f" ({n} × {n}) is the joint-space inertia of the limbs with the base held fixed. Elements are "
                "numbered as in M (rows and columns 1-6: the base)."]
               + _root_motor(d)))
    d.matrix("M_bb", Math("M_bb", "M_{bb}"), M[:6, :6], symmetric=True, element=el(0, 0))
    d.matrix("M_bj", Math("M_bj", "M_{bj}"), M[:6, 6:], element=el(0, 6))
    d.matrix("M_jj", Math("M_jj", "M_{jj}"), M[6:, 6:], symmetric=True, element=el(6, 6))
    _fallback(d, "M")


def build_base_friction(d):
    """The free-flyer's own friction (MJCF: a free joint's ``damping``) on the six base rows of ``τ_f``,
    from the floating robot's ``τ_f`` (its motor inertia, if any, is on the diagonal of ``M_bb`` above)."""
    fr = d.floating_robot
    if not fr.joints[0].has_friction:
        return
    vb = sp.symbols("v_bx v_by v_bz ω_bx ω_by ω_bz", real=True)
    tf = sp.Matrix(fr.friction_torque(numeric=d.o.numeric))[:6, :]
    tf = clean(tf.xreplace(dict(zip(list(fr.qd)[:6], vb))))
    d.doc.data["quantities"]["friction_base"] = tf
    d.add(Para([f"The free-flyer {d.root.name!r} has friction of its own, on each of the base's six velocities "
                "(the base rows of τ_f; ", Math("v_b = [v_bx, v_by, v_bz]", "v_b = [v_{bx}, v_{by}, v_{bz}]"),
                " and ", Math("ω_b", r"\omega_b"), " in the base frame):"]),
          Equation(Math("τ_f,b(v)", r"\tau_{f,b}(v)"), tf, key="friction_base"))


def dynamics_heading(d):
    """The "Dynamics" heading of a floating base, once (instead of the fixed-base one)."""
    if not d.once("dynamics heading"):
        return
    d.heading("Dynamics")
    d.add(Para(["The equations of motion in the velocity coordinates v (nv entries): ",
                Math("M(q) v̇ + h(q, v) = [0; τ] + Σ_c J_cᵀ f_c",
                     r"M(q)\,\dot v + h(q, v) = \begin{bmatrix} 0 \\ \tau \end{bmatrix} + \sum_c J_c^T f_c"),
                ": the base is not actuated (its six rows are zero on the right but for the contact forces ",
                Math("f_c", "f_c"), "), and ", Math("h = C(q, v) v + g(q)", "h = C(q, v)\\,v + g(q)"),
                " holds the Coriolis, centrifugal and gravity terms."]))


def build_not_printed(d):
    if not d.once("floating not printed"):
        return
    d.add(Para(["On a floating base, C(q, v), g(q) and the equations of motion depend on the base orientation "
                "(the quaternion) and on the base velocity; they are not printed here. The joint rows of g are "
                "the fixed-base limbs' g with the gravity vector turned into the base frame, ",
                Math("R(q_b)ᵀ g_0", r"R(q_b)^T g_0"), "."]), d.export_note(Math("h(q, v)", "h(q, v)")))


def derive_floating(robot, sections=(), options: Options | None = None) -> Result:
    """:func:`symkin.report.derivation.derive` of a floating-base robot (raises ``UserError`` with the
    reason when it cannot be printed, :func:`unsupported`)."""
    reason = unsupported(robot)
    if reason:
        raise UserError(reason)
    d = FloatingDerivation(robot, options)
    return Result(d.build(list(sections)), d.notation)


__all__ = ["derive_floating", "unsupported", "FloatingDerivation", "base_rotation", "BASE_NAMES"]
