"""``symkin derive ROBOT --steps``: the kinematics and statics as the course notes take them.

Forward kinematics (Spong, Hutchinson & Vidyasagar, ch. 3): the running products
``T_0^1 = A_1``, ``T_0^2 = T_0^1 A_2``, ..., ``T_0^n``, each from the one before. The Jacobian
(ch. 4) column by column from those frames: for a revolute joint ``J_i = [z_{i−1} × (o_n − o_{i−1});
z_{i−1}]``, for a prismatic one ``[z_{i−1}; 0]``, with ``z_{i−1}`` and ``o_{i−1}`` the axis and
origin of frame ``i−1`` (the joint's axis in standard DH; in modified DH, Craig's, joint ``i`` turns
about ``z_i`` of frame ``i``). Statics: ``τ = Jᵀ F`` for a wrench ``F = [f; n]`` at the tool origin,
joint by joint ``τ_i = J_iᵀ F``. ``det J`` and the singular configurations are the ``det`` section.

:func:`kinematic_steps` returns the raw products and columns for checking (the last product is
``forward_kinematics()``, the columns are ``jacobian()``'s).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..model import Convention, JointType
from . import sections
from .document import Equation, Math, Para

FORCE = sp.symbols("f_x f_y f_z n_x n_y n_z", real=True)


@dataclass
class KinematicSteps:
    """``T[i]`` = ``T_0^i`` (``T[0]`` the base, ``T[n]`` the tool, after ``T_tool``); ``axis[i]``,
    ``origin[i]`` the axis and a point of joint ``i + 1`` (base frame); ``columns[i]`` (6 x 1) of J."""
    T: list
    axis: list
    origin: list
    columns: list

    def torque(self, F=FORCE):
        """``τ = Jᵀ F`` joint by joint (a list)."""
        F = sp.Matrix(F)
        return [(c.T * F)[0, 0] for c in self.columns]


def supported(robot) -> bool:
    return robot.convention in (Convention.DH, Convention.MDH) and len(robot.tips) == 1 and \
        len(robot.joints) == robot.n and all(j.mimic is None for j in robot.joints)


def kinematic_steps(robot, numeric=False) -> KinematicSteps:
    """The running products and the Jacobian's columns of a DH / MDH chain (module doc)."""
    A = robot.link_transforms(numeric=numeric)
    base = sp.Matrix(robot.base)
    tool = sp.Matrix(robot.tool)
    if numeric:
        base, tool = base.subs(robot.parameter_values), tool.subs(robot.parameter_values)
    T = [base]
    for Ai in A:
        T.append(T[-1] * Ai)
    # the joint's frame: T_0^(i-1) in standard DH, T_0^i in Craig's (its motion about z_i moves
    # neither z_i nor the line through o_i)
    frames = T[1:] if robot.convention is Convention.MDH else T[:-1]
    T[-1] = T[-1] * tool
    axis = [F[:3, 2] for F in frames]
    origin = [F[:3, 3] for F in frames]
    o_n = T[-1][:3, 3]
    columns = []
    for j, z, o in zip(robot.joints, axis, origin):
        if j.type is JointType.PRISMATIC:
            columns.append(sp.Matrix.vstack(z, sp.zeros(3, 1)))
        else:
            columns.append(sp.Matrix.vstack(z.cross(o_n - o), z))
    return KinematicSteps(T, axis, origin, columns)


def _frame_steps(d):
    return d.memo("kinematic steps", lambda: kinematic_steps(d.robot, d.o.numeric))


def build_fk_steps(d):
    r, n = d.robot, d.robot.n
    d.heading("Worked solution: forward kinematics")
    if not supported(r):
        d.add(Para(["The step-by-step products are written for a serial DH or modified-DH chain; "
                    "the forward kinematics section (--fk) prints this robot's poses."]))
        return
    s = _frame_steps(d)
    d.add(Para(["Each frame from the one before, ", Math("T_0^i = T_0^(i−1) A_i", r"T_0^{i} = T_0^{i-1} A_i"),
                " (the A_i of the forward kinematics)" +
                (", starting from the base transform" if r.base != sp.eye(4) else "") + ":"]))
    for i in range(1, n + 1):
        lhs = Math(f"T_0^{i}", f"T_0^{{{i}}}")
        if i == 1:
            chain = [Math("T_base A_1", r"T_{\mathrm{base}} A_1")] if r.base != sp.eye(4) else [Math("A_1", "A_1")]
        else:
            chain = [Math(f"T_0^{i - 1} A_{i}", f"T_0^{{{i - 1}}} A_{{{i}}}")]
        if i == n and r.tool != sp.eye(4):
            chain = [Math(chain[0].text + " T_tool", chain[0].latex + r"\, T_{\mathrm{tool}}")]
        M = d.shown(f"steps_T_0^{i}", lambda i=i: s.T[i])
        d.matrix(f"steps_T_0^{i}", lhs, M, name=f"(T_0^{i})", chain=chain, rows=3)


def build_jacobian_steps(d):
    r, n = d.robot, d.robot.n
    d.heading("Worked solution: the Jacobian column by column")
    if not supported(r):
        d.add(Para(["The column-by-column construction is written for a serial DH or modified-DH chain; "
                    "the Jacobian section (--jacobian) prints this robot's J."]))
        return
    s = _frame_steps(d)
    mdh = r.convention is Convention.MDH
    d.add(Para(["Joint i moves the tool about (revolute) or along (prismatic) the axis ",
                Math("z_i" if mdh else "z_(i−1)", "z_i" if mdh else "z_{i-1}"), " through ",
                Math("o_i" if mdh else "o_(i−1)", "o_i" if mdh else "o_{i-1}"),
                " (the third column and the origin of T_0^" + ("i" if mdh else "(i−1)") + "), so its column is ",
                Math("[z × (o_n − o); z]", r"\begin{bmatrix} z \times (o_n - o) \\ z \end{bmatrix}"),
                " for a revolute joint and ", Math("[z; 0]", r"\begin{bmatrix} z \\ 0 \end{bmatrix}"),
                " for a prismatic one:"]))
    for k in range(n):
        i = k + 1
        sub = i if mdh else i - 1
        z, o = f"z_{sub}", f"o_{sub}"
        zl, ol = f"z_{{{sub}}}", f"o_{{{sub}}}"
        d.add(Equation(Math(z, zl), d.shown(f"steps_z_{sub}", lambda k=k: s.axis[k]), key=f"steps_z[{i}]"))
        if r.joints[k].type is JointType.PRISMATIC:
            rule = Math(f"[{z}; 0]", r"\begin{bmatrix} %s \\ 0 \end{bmatrix}" % zl)
        else:
            d.add(Equation(Math(o, ol), d.shown(f"steps_o_{sub}", lambda k=k: s.origin[k]), key=f"steps_o[{i}]"))
            rule = Math(f"[{z} × (o_{n} − {o}); {z}]",
                        r"\begin{bmatrix} %s \times (o_{%d} - %s) \\ %s \end{bmatrix}" % (zl, n, ol, zl))
        M = d.shown(f"steps_J_{i}", lambda k=k: s.columns[k])
        d.matrix(f"steps_J_{i}", Math(f"J_{i}", f"J_{{{i}}}"), M, name=f"(J_{i})", chain=[rule])
    d.add(Para(["Side by side, ", Math("J = [J_1 ⋯ J_%d]" % n, r"J = [J_1 \cdots J_{%d}]" % n),
                "; its determinant, factored, and the singular configurations:"]))
    if "det" not in d.doc.data.get("sections", []):
        sections.SECTIONS["det"].build(_NoHeading(d))


class _NoHeading:
    """The derivation, with its section heading left out (``det J`` inside the worked Jacobian)."""

    def __init__(self, d):
        self._d = d

    def heading(self, *_):
        pass

    def __getattr__(self, name):
        return getattr(self._d, name)


def build_statics(d):
    r = d.robot
    d.heading("Worked solution: statics")
    if not supported(r):
        d.add(Para(["τ = Jᵀ F: the joint torques that hold a wrench F at the tool (the Jacobian section prints J)."]))
        return
    s = _frame_steps(d)
    d.add(Para(["The joint torques (forces, for a prismatic joint) that hold a wrench ",
                Math("F = [f_x, f_y, f_z, n_x, n_y, n_z]ᵀ", r"F = [f_x, f_y, f_z, n_x, n_y, n_z]^T"),
                " (a force and a moment at the tool origin, base axes) in equilibrium: ",
                Math("τ = Jᵀ F", r"\tau = J^T F"), ", joint by joint ", Math("τ_i = J_iᵀ F", r"\tau_i = J_i^T F"),
                " (gravity aside):"]))
    tau = d.shown("steps_statics", lambda: sp.Matrix(s.torque()))
    d.matrix("steps_statics", Math("τ", r"\tau"), tau, name="τ", chain=[Math("Jᵀ F", "J^T F")])
    if d.once("ik steps note"):
        d.add(Para(["The closed-form inverse kinematics, step by step, is --ik."]))


sections.register(sections.Section("fk_steps", "the worked forward kinematics", build_fk_steps, "steps",
                                   default=False), before="steps")
sections.register(sections.Section("jacobian_steps", "the worked Jacobian", build_jacobian_steps, "steps",
                                   default=False), before="steps")
sections.register(sections.Section("statics", "the worked statics τ = Jᵀ F", build_statics, "steps",
                                   default=False), before="steps")
