"""``symkin derive ROBOT --steps``: the kinematics and statics as the course notes take them.

Forward kinematics (Spong, Hutchinson & Vidyasagar, ch. 3): the running products, each frame from
the one it hangs from, ``T_0^i = T_0^(p(i)) A_i`` (``p(i) = i − 1`` in a chain; the base is
``T_0^0``). ``A_i`` is a DH or modified-DH link transform; for a URDF (or MJCF) joint ``A_i = O_i
e^([ξ_i] q_i)``, its constant origin ``O_i`` then its motion about (along) its axis; for a product of
exponentials (Lynch & Park, ch. 4) ``A_i = e^([S_i] q_i)`` with ``S_i`` the space-frame screw at
home, and the tool's home pose ``M`` comes last, ``T = e^([S_1] q_1) ⋯ e^([S_n] q_n) M``.

The Jacobian (ch. 4) column by column from those frames: joint i's axis ``z`` and a point ``o`` of
it in the base frame give ``J_i = [z × (o_n − o); z]`` for a revolute joint, ``[z × (o_n − o) + h z;
z]`` for a screw of pitch ``h``, ``[z; 0]`` for a prismatic one. In standard DH they are ``z_{i−1}``
and ``o_{i−1}``, the axis and origin of frame ``i−1``; in modified DH (Craig's) joint ``i`` turns
about ``z_i`` of frame ``i``; otherwise they are the joint's axis turned into the base frame and a
point of it (the origin of its joint frame, or for a screw given by a point off that origin, the foot
of the perpendicular from it). A tree has a Jacobian per tool frame, whose columns are those of the
joints on its branch (the others 0). Statics: ``τ = Jᵀ F`` for a wrench ``F = [f; n]`` at the tool
origin, joint by joint ``τ_i = J_iᵀ F``. ``det J`` and the singular configurations are the ``det``
section.

:func:`kinematic_steps` returns the raw products, axes and columns for checking (each tip's pose is
``forward_kinematics(link=tip)``, its columns ``jacobian(link=tip)``'s).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .. import kinematics as kin
from ..model import Convention, JointType
from ..printing.notation import one_line
from ..printing.printers import latex, text
from . import sections
from .document import Equation, Math, Para
from .latex import latex_escape

FORCE = sp.symbols("f_x f_y f_z n_x n_y n_z", real=True)


@dataclass
class Tip:
    """A tool frame: its pose, the joints on its branch (0-based, from the base), the link it is
    fixed to (``body``: 1-based index of ``T``, 0 the base) with its constant ``offset``, and the
    Jacobian's ``n`` columns (6 x 1; zero off the branch)."""
    name: str
    pose: sp.Matrix
    branch: list
    body: int
    offset: sp.Matrix
    columns: list


@dataclass
class KinematicSteps:
    """``T[0]`` the base, ``T[i]`` = ``T_0^i`` the frame of link ``i`` (hanging from ``T[parent[i]]``
    through ``A[i - 1]``); ``axis[k]``, ``origin[k]``, ``pitch[k]`` joint ``k + 1``'s axis, a point of
    it (base frame) and its screw pitch; ``origin_factor[k]`` / ``motion[k]`` the URDF factors
    ``O_i`` and ``e^([ξ_i] q_i)`` of ``A_i``; ``tips`` every tool frame. A serial chain's ``pose`` and
    ``columns`` are its one tip's."""
    T: list
    A: list
    parent: list
    axis: list
    origin: list
    pitch: list
    origin_factor: list
    motion: list
    tips: list = field(default_factory=list)

    @property
    def pose(self):
        return self.tips[0].pose

    @property
    def columns(self):
        return self.tips[0].columns

    def torque(self, F=FORCE, tip=0):
        """``τ = Jᵀ F`` joint by joint (a list), for the tip number ``tip``."""
        F = sp.Matrix(F)
        return [(c.T * F)[0, 0] for c in self.tips[tip].columns]


def supported(robot) -> bool:
    """One-degree-of-freedom joints driven each by its own coordinate (no mimic, no ball or free joint)."""
    return len(robot.joints) == robot.n and all(j.mimic is None and j.type in ONE_DOF for j in robot.joints)


ONE_DOF = (JointType.REVOLUTE, JointType.PRISMATIC, JointType.SCREW)


def _dh(robot) -> bool:
    return robot.convention in (Convention.DH, Convention.MDH) and all("a" in j.table for j in robot.joints)


def kinematic_steps(robot, numeric=False) -> KinematicSteps:
    """The running products, joint axes and Jacobian columns of ``robot`` (module doc)."""
    c = robot.chain(numeric)
    q = list(robot.q)
    joint_frames, link_frames = kin.body_poses(c, q)
    T = [sp.Matrix(c.base)] + [sp.Matrix(F) for F in link_frames]
    parent = [None] + [p + 1 for p in c.parent]
    motion = [sp.Matrix(kin.joint_motion(c, i, q[i])) for i in range(c.nb)]
    A = [sp.Matrix(c.pre[i]) * motion[i] * sp.Matrix(c.post[i]) for i in range(c.nb)]
    mdh = robot.convention is Convention.MDH and _dh(robot)
    axis, origin, pitch = [], [], []
    for i in range(c.nb):
        twist = sp.Matrix(c.twist[i])
        v, w = twist[:3, 0], twist[3:, 0]
        # Craig's frame i: the motion about z_i leaves z_i and the line through o_i where they are
        F = sp.Matrix(link_frames[i]) if mdh else sp.Matrix(joint_frames[i])
        R = F[:3, :3]
        if c.types[i] is JointType.PRISMATIC:
            axis.append(R * v)
            origin.append(F[:3, 3])
            pitch.append(sp.Integer(0))
            continue
        point = sp.zeros(3, 1) if mdh else w.cross(v) / w.dot(w)     # the axis' foot from the frame origin
        axis.append(R * w)
        origin.append(F[:3, 3] + R * point)
        pitch.append(sp.simplify(w.dot(v) / w.dot(w)) if c.types[i] is JointType.SCREW else sp.Integer(0))
    tips = []
    for name in robot.tips:
        b, offset = c.frame(name)
        pose = (T[b + 1] if b >= 0 else T[0]) * sp.Matrix(offset)
        branch = [] if b < 0 else list(c.support[b])
        o_n = pose[:3, 3]
        columns = []
        for k in range(c.nb):
            if k not in branch:
                columns.append(sp.zeros(6, 1))
            elif c.types[k] is JointType.PRISMATIC:
                columns.append(sp.Matrix.vstack(axis[k], sp.zeros(3, 1)))
            else:
                columns.append(sp.Matrix.vstack(axis[k].cross(o_n - origin[k]) + pitch[k] * axis[k], axis[k]))
        tips.append(Tip(name, pose, branch, b + 1, sp.Matrix(offset), columns))
    origin_factor = [sp.Matrix(c.pre[i]) for i in range(c.nb)]
    return KinematicSteps(T, A, parent, axis, origin, pitch, origin_factor, motion, tips)


def _frame_steps(d):
    return d.memo("kinematic steps", lambda: kinematic_steps(d.robot, d.o.numeric))


def _section(d, title, unsupported):
    """Start a worked-solution section: its heading, then the frames' steps, or ``None`` (after the
    sentence ``unsupported``) for a robot whose joints the steps are not written for."""
    d.heading(f"Worked solution: {title}")
    if not supported(d.robot):
        d.add(Para([unsupported]))
        return None
    return _frame_steps(d)


def _folded(s, n) -> bool:
    """A serial chain whose one tool frame is on the last link: ``T_0^n`` includes the tool offset."""
    return len(s.tips) == 1 and s.tips[0].body == n and s.parent == [None] + list(range(n))


def _tip_label(tip, serial, n):
    """``o_n`` / ``T_0^n`` of a chain's tool, ``o_tip`` / ``T_0^tip`` of a tree's tool frame."""
    if serial:
        return str(n), str(n)
    name = one_line(tip.name)
    return name, r"\mathrm{%s}" % latex_escape(name)


def _intro(lhs, rule):
    """The sentence before a matrix printed element by element: its name and the rule it comes from."""
    return ["The elements of ", lhs, " = ", rule, ":"]


def _T(i):
    return Math(f"T_0^{i}", f"T_0^{{{i}}}")


def _exp(d, name, k):
    """``e^([S_i] q_i)`` with the joint's own variable (``t_2``, ``θ_2``)."""
    qk = d.robot.q[k]
    return Math(f"e^([{name}_{k + 1}] {text(qk, d.notation)})",
                r"e^{[%s_{%d}]\, %s}" % ({"S": "S", "ξ": r"\xi"}[name], k + 1, latex(qk, d.notation)))


# ----------------------------------------------------------------------------- forward kinematics
def build_fk_steps(d):
    r, n = d.robot, d.robot.n
    s = _section(d, "forward kinematics", "The step-by-step products are written for joints of one degree of "
                 "freedom, each driven by its own coordinate; the forward kinematics section (--fk) prints this "
                 "robot's poses.")
    if s is None:
        return
    serial = _folded(s, n)
    poe, dh = r.convention is Convention.POE, _dh(r)
    chain_rule = Math("T_0^i = T_0^(i−1) A_i", r"T_0^{i} = T_0^{i-1} A_i") if s.parent == [None] + list(range(n)) \
        else Math("T_0^i = T_0^p(i) A_i", r"T_0^{i} = T_0^{p(i)} A_i")
    if dh:
        d.add(Para(["Each frame from the one " + ("before" if "i−1" in chain_rule.text else
                                                  "it hangs from (its parent p(i), 0 the base)") + ", ", chain_rule,
                    " (the A_i of the forward kinematics)" +
                    (", starting from the base transform" if r.base != sp.eye(4) else "") + ":"]))
    elif poe:
        d.add(Para(["The product of exponentials, one factor at a time: ",
                    Math("T_0^i = T_0^(i−1) e^([S_i] q_i)", r"T_0^{i} = T_0^{i-1} e^{[S_i] q_i}"),
                    " (the screw S_i of the table, at home, in the base frame), and last the home pose M of the "
                    "tool: ", Math("T = e^([S_1] q_1) ⋯ e^([S_n] q_n) M", r"T = e^{[S_1] q_1} \cdots e^{[S_n] q_n} M"),
                    ":"]))
    else:
        d.add(Para(["Each joint's transform is its origin O_i (the constant placement of the joint frame in its "
                    "parent link's frame, from the joint table) times its motion about (along) its axis, ",
                    Math("A_i = O_i e^([ξ_i] q_i)", r"A_i = O_i\, e^{[\xi_i] q_i}"),
                    "; each frame from its parent's (0 the base), ", chain_rule, ":"]))
    for k in range(n):
        i, p = k + 1, s.parent[k + 1]
        if not dh and not poe:
            if s.origin_factor[k] != sp.eye(4):
                d.add(Equation(Math(f"O_{i}", f"O_{{{i}}}"), d.shown(f"steps_O_{i}", lambda k=k: s.origin_factor[k]),
                               key=f"steps_O[{i}]"))
            d.matrix(f"steps_motion_{i}", _exp(d, "ξ", k),
                     d.shown(f"steps_motion_{i}", lambda k=k: s.motion[k]), name=f"E{i}")
        factor = _exp(d, "S", k) if poe else Math(f"A_{i}", f"A_{{{i}}}")
        if p == 0:
            chain = Math(f"T_base {factor.text}", r"T_{\mathrm{base}} " + factor.latex) if r.base != sp.eye(4) \
                else factor
        else:
            chain = Math(f"T_0^{p} {factor.text}", f"T_0^{{{p}}} {factor.latex}")
        M = s.T[i]
        if serial and i == n and s.tips[0].offset != sp.eye(4):
            tool = "M" if poe else "T_tool"
            chain = Math(f"{chain.text} {tool}", chain.latex + (r"\, M" if poe else r"\, T_{\mathrm{tool}}"))
            M = s.pose
        M = d.shown(f"steps_T_0^{i}", lambda M=M: M)
        d.matrix(f"steps_T_0^{i}", _T(i), M, name=f"(T_0^{i})", chain=[chain], rows=3, intro=_intro(_T(i), chain))
    if serial:
        return
    for t in s.tips:                       # a tree: every tool frame on the link that carries it
        if len(s.tips) == 1 and t.offset == sp.eye(4) and t.body:
            continue                       # the tool is the frame of its link (o_n below is its origin)
        label, latex_label = _tip_label(t, False, n)
        parts = ([f"T_0^{t.body}"] if t.body else ["T_base"] if r.base != sp.eye(4) else []) + \
            ([f"T_{label}"] if t.offset != sp.eye(4) else [])
        chain = Math(" ".join(parts) or "I", " ".join(
            [f"T_0^{{{t.body}}}" if t.body else r"T_{\mathrm{base}}"] +
            ([r"T_{%s}" % latex_label] if t.offset != sp.eye(4) else [])))
        M = d.shown(f"steps_T_0^{t.name}", lambda t=t: t.pose)
        lhs = Math(f"T_0^{label}", f"T_0^{{{latex_label}}}")
        d.matrix(f"steps_T_0^{t.name}", lhs, M, name=f"(T_0^{label})", chain=[chain], rows=3, intro=_intro(lhs, chain))


# ----------------------------------------------------------------------------- Jacobian
def _axis_labels(r, s, k):
    """``(z, o)`` labels (text, LaTeX) of joint ``k + 1``'s axis and point: standard DH names them
    after the frame the joint turns (the one before, or its parent's in a tree)."""
    sub = s.parent[k + 1] if _dh(r) and r.convention is Convention.DH else k + 1
    return (f"z_{sub}", f"z_{{{sub}}}"), (f"o_{sub}", f"o_{{{sub}}}")


def build_jacobian_steps(d):
    r, n = d.robot, d.robot.n
    s = _section(d, "the Jacobian column by column", "The column-by-column construction is written for joints of "
                 "one degree of freedom, each driven by its own coordinate; the Jacobian section (--jacobian) prints "
                 "this robot's J.")
    if s is None:
        return
    if _dh(r):
        mdh = r.convention is Convention.MDH
        prev = ("(i−1)", "{i-1}") if s.parent == [None] + list(range(n)) else ("p(i)", "{p(i)}")
        sub, subl = ("i", "i") if mdh else prev
        where = [Math(f"z_{sub}", f"z_{subl}"), " through ", Math(f"o_{sub}", f"o_{subl}"),
                 f" (the third column and the origin of T_0^{sub})"]
    else:
        where = [Math("z_i", "z_i"), " through the point ", Math("o_i", "o_i"),
                 " (its axis in its joint frame turned into the base frame, and that frame's origin" +
                 (" moved to the foot of the axis" if r.convention is Convention.POE else "") + ")"]
    d.add(Para(["Joint i moves the tool about (revolute) or along (prismatic) the axis "] + where +
               [", so its column is ", Math("[z × (o_n − o); z]", r"\begin{bmatrix} z \times (o_n - o) \\ z \end{bmatrix}"),
                " for a revolute joint", ", " if any(h != 0 for h in s.pitch) else "",
                Math("[z × (o_n − o) + h z; z]", r"\begin{bmatrix} z \times (o_n - o) + h z \\ z \end{bmatrix}")
                if any(h != 0 for h in s.pitch) else "",
                " for a screw of pitch h" if any(h != 0 for h in s.pitch) else "",
                " and ", Math("[z; 0]", r"\begin{bmatrix} z \\ 0 \end{bmatrix}"), " for a prismatic one" +
                ("; a tree has one Jacobian per tool frame, the columns of the joints off its branch 0" if len(s.tips) > 1
                 else "") + ":"]))
    shown_axis = set()
    for t in s.tips:
        serial = len(s.tips) == 1
        label, latex_label = _tip_label(t, True, t.body) if serial and t.offset == sp.eye(4) and t.body \
            else _tip_label(t, _folded(s, n), n)
        off = [k for k in range(n) if k not in t.branch]
        if serial and off:
            d.add(Para(["Joints " + ", ".join(str(k + 1) for k in off) + " are not on the tool's branch: "
                        "their columns are 0."]))
        if not serial:
            d.add(Para([f"The tool frame {one_line(t.name)}, at ", Math(f"o_{label}", f"o_{{{latex_label}}}"),
                        " (the origin of ", Math(f"T_0^{label}", f"T_0^{{{latex_label}}}"), "):"]))
        for k in t.branch:
            i = k + 1
            (z, zl), (o, ol) = _axis_labels(r, s, k)
            if k not in shown_axis:
                d.add(Equation(Math(z, zl), d.shown(f"steps_{z}", lambda k=k: s.axis[k]), key=f"steps_z[{i}]"))
                if r.joints[k].type is not JointType.PRISMATIC:
                    d.add(Equation(Math(o, ol), d.shown(f"steps_{o}", lambda k=k: s.origin[k]), key=f"steps_o[{i}]"))
                    if s.pitch[k] != 0:
                        d.add(Equation(Math(f"h_{i}", f"h_{{{i}}}"), d.value(s.pitch[k]), key=f"steps_h[{i}]"))
                shown_axis.add(k)
            if r.joints[k].type is JointType.PRISMATIC:
                rule = Math(f"[{z}; 0]", r"\begin{bmatrix} %s \\ 0 \end{bmatrix}" % zl)
            else:
                h, hl = (f" + h_{i} {z}", r" + h_{%d} %s" % (i, zl)) if s.pitch[k] != 0 else ("", "")
                rule = Math(f"[{z} × (o_{label} − {o}){h}; {z}]",
                            r"\begin{bmatrix} %s \times (o_{%s} - %s)%s \\ %s \end{bmatrix}" % (zl, latex_label, ol, hl, zl))
            key = f"steps_J_{i}" if serial else f"steps_J_{t.name}_{i}"
            lhs = Math(f"J_{i}", f"J_{{{i}}}") if serial else Math(f"J_{label},{i}", f"J_{{{latex_label},{i}}}")
            M = d.shown(key, lambda t=t, k=k: t.columns[k])
            d.matrix(key, lhs, M, name=f"(J_{i})" if serial else f"(J_{label},{i})", chain=[rule],
                     intro=_intro(lhs, rule))
    if len(s.tips) > 1:
        return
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


# ----------------------------------------------------------------------------- statics
def build_statics(d):
    r = d.robot
    s = _section(d, "statics", "τ = Jᵀ F: the joint torques that hold a wrench F at the tool (the Jacobian section "
                 "prints J).")
    if s is None:
        return
    d.add(Para(["The joint torques (forces, for a prismatic joint) that hold a wrench ",
                Math("F = [f_x, f_y, f_z, n_x, n_y, n_z]ᵀ", r"F = [f_x, f_y, f_z, n_x, n_y, n_z]^T"),
                " (a force and a moment at the tool origin, base axes) in equilibrium: ",
                Math("τ = Jᵀ F", r"\tau = J^T F"), ", joint by joint ", Math("τ_i = J_iᵀ F", r"\tau_i = J_i^T F"),
                " (gravity aside)" + ("; for each tool frame of the tree" if len(s.tips) > 1 else "") + ":"]))
    for m, t in enumerate(s.tips):
        if len(s.tips) == 1:
            key, lhs, rule = "steps_statics", Math("τ", r"\tau"), Math("Jᵀ F", "J^T F")
        else:
            label, latex_label = _tip_label(t, False, r.n)
            key = f"steps_statics_{t.name}"
            lhs = Math(f"τ_{label}", r"\tau_{%s}" % latex_label)
            rule = Math(f"J_{label}ᵀ F", r"J_{%s}^T F" % latex_label)
        tau = d.shown(key, lambda m=m: sp.Matrix(s.torque(tip=m)))
        d.matrix(key, lhs, tau, name="τ" if len(s.tips) == 1 else f"(τ_{label})", chain=[rule], intro=_intro(lhs, rule))
    if d.once("ik steps note"):
        d.add(Para(["The closed-form inverse kinematics, step by step, is --ik."]))


sections.register(sections.Section("fk_steps", "the worked forward kinematics", build_fk_steps, "steps",
                                   default=False), before="steps")
sections.register(sections.Section("jacobian_steps", "the worked Jacobian", build_jacobian_steps, "steps",
                                   default=False), before="steps")
sections.register(sections.Section("statics", "the worked statics τ = Jᵀ F", build_statics, "steps",
                                   default=False), before="steps")
