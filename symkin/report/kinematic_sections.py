"""The kinematic sections of ``symkin derive``: the joint table, the ``A_i``, ``T_0^n`` (with the wrist
centre and rotation blocks of a spherical wrist), the Jacobian, ``det J`` and the singular configurations."""
from __future__ import annotations

import sympy as sp

from ..model import Convention, JointType
from ..printing.notation import one_line
from ..printing.numbers import clean
from ..printing.printers import latex, text
from . import sections
from .bounded import bounded_pose, skipped
from .document import Bullets, Equation, Math, Para, Table
from .latex import latex_escape

sections.add_group("fk", "the joint table, each A_i and T_0^n")
sections.add_group("jacobian", "the Jacobian, det J and the singular configurations")


# ----------------------------------------------------------------------------- the joint table
def build_table(d):
    r = d.robot
    joints, q = r.joints, list(r.q)
    if r.convention in (Convention.DH, Convention.MDH) and all("a" in j.table for j in joints):
        mdh = r.convention is Convention.MDH
        if mdh:
            header = ["i", Math("α_{i-1}", r"\alpha_{i-1}"), Math("a_{i-1}", r"a_{i-1}"), Math("d_i", "d_i"),
                      Math("θ_i", r"\theta_i")]
        else:
            header = ["i", Math("a_i", "a_i"), Math("α_i", r"\alpha_i"), Math("d_i", "d_i"), Math("θ_i", r"\theta_i")]
        rows = []
        for k, j in enumerate(joints):
            t = j.table
            theta, dd = t["theta"], t["d"]
            if j.type is JointType.REVOLUTE:
                theta = q[k] + theta
            else:
                dd = dd + q[k]
            a, alpha = d.value(t["a"]), d.value(t["alpha"])
            cells = [alpha, a] if mdh else [a, alpha]
            rows.append([str(k + 1)] + [clean(c) for c in cells + [d.value(dd), d.value(theta)]])
        d.heading("Denavit-Hartenberg table" + (" (modified, Craig)" if mdh else ""))
        d.add(Table(header, rows))
        if mdh:
            d.add(Para(["Each ", Math("A_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)",
                                      r"A_i = R_x(\alpha_{i-1})\, T_x(a_{i-1})\, R_z(\theta_i)\, T_z(d_i)"), "."]))
        else:
            d.add(Para(["Each ", Math("A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)",
                                      r"A_i = R_z(\theta_i)\, T_z(d_i)\, T_x(a_i)\, R_x(\alpha_i)"), "."]))
    elif r.convention is Convention.POE:
        header = ["i", "joint", "type", Math("ω_i", r"\omega_i"), Math("q_i", r"q_i"), Math("h_i", "h_i"),
                  Math("ξ_i = [v; ω]", r"\xi_i = [v;\ \omega]")]
        rows = []
        for k, j in enumerate(joints):
            t = j.table
            rows.append([str(k + 1), one_line(j.name), j.type.value, clean(d.value(sp.Matrix(t.get("axis", j.axis)).T)),
                         clean(d.value(sp.Matrix(t["point"]).T)) if "point" in t else "-",
                         clean(d.value(t.get("pitch", 0))) if j.type is not JointType.PRISMATIC else "∞",
                         clean(d.value(j.twist.T))])
        d.heading("Screw axes (space frame, at q = 0)")
        d.add(Table(header, rows))
    else:
        header = ["i", "joint", "type", "origin xyz", "origin rpy", "axis"]
        rows = []
        for k, j in enumerate(joints):
            t = j.table
            rows.append([str(k + 1), one_line(j.name), t.get("urdf_type", j.type.value),
                         clean(d.value(sp.Matrix(t["xyz"]).T)) if "xyz" in t else "-",
                         clean(d.value(sp.Matrix(t["rpy"]).T)) if "rpy" in t else "-",
                         clean(d.value(sp.Matrix(t.get("axis", list(j.axis))).T))])
        d.heading("Joints")
        d.add(Table(header, rows))


# ----------------------------------------------------------------------------- A_i
def _poe(d):
    return d.robot.convention is Convention.POE


def build_A(d):
    r = d.robot
    d.heading("Forward kinematics")
    A = r.link_transforms(numeric=d.o.numeric)
    for k in range(len(A)):                         # every moving joint (a mimic joint too)
        i = k + 1
        if _poe(d):
            lhs = Math(f"e^([ξ_{i}] q_{i})", r"e^{[\xi_{%d}]\, q_{%d}}" % (i, i))
        else:
            lhs = Math(f"A_{i}", f"A_{{{i}}}")
        M = d.shown(f"A_{i}", lambda k=k: A[k])
        d.matrix(f"A_{i}", lhs, M, name=f"(A_{i})" if not _poe(d) else f"E{i}")


# ----------------------------------------------------------------------------- T_0^n
def _product(d):
    r, n = d.robot, len(d.robot.joints)           # one A_i per moving joint, mimic joints included
    if _poe(d):
        t = " ".join(f"e^([ξ_{i}] q_{i})" for i in range(1, n + 1)) + " M"
        la = " ".join(r"e^{[\xi_{%d}] q_{%d}}" % (i, i) for i in range(1, n + 1)) + " M"
    else:
        t = " ".join(f"A_{i}" for i in range(1, n + 1)) if n <= 4 else f"A_1 A_2 ⋯ A_{n}"
        la = " ".join(f"A_{{{i}}}" for i in range(1, n + 1)) if n <= 4 else f"A_1 A_2 \\cdots A_{{{n}}}"
    if r.base != sp.eye(4):
        t, la = "T_base " + t, r"T_{\mathrm{base}}\," + la
    if r.tool != sp.eye(4) and not _poe(d):
        t, la = t + " T_tool", la + r"\, T_{\mathrm{tool}}"
    return Math(t, la)


def _T_element(i, j):
    if j == 3:
        return Math("p_" + "xyz"[i], "p_" + "xyz"[i])
    return Math(f"r_{i + 1}{j + 1}", "r_{%d%d}" % (i + 1, j + 1))


def build_T(d):
    r, n = d.robot, len(d.robot.joints)
    if "A" not in d.doc.data.get("sections", []):
        d.heading("Forward kinematics")
    if r.base != sp.eye(4):
        d.add(Equation(Math("T_base", r"T_{\mathrm{base}}"), clean(d.value(r.base)), key="T_base"))
    if _poe(d):
        d.add(Equation(Math("M", "M"), clean(d.value(r.tool)), key="M_home"))
    elif r.tool != sp.eye(4):
        d.add(Equation(Math("T_tool", r"T_{\mathrm{tool}}"), clean(d.value(r.tool)), key="T_tool"))
    if len(r.tips) > 1:
        for tip in r.tips:
            _branch_pose(d, tip)
        return
    wrist(d)
    lhs = Math(f"T_0^{n}", f"T_0^{{{n}}}")
    pose = bounded_pose(d)
    if pose is None:
        skipped(d, "T", lhs, "its elements together expand to more")
        return
    T = d.shown("T", lambda: pose)
    d.add(Para(["The pose of the tool in the base frame:"]))
    product = _product(d)
    intro = [Math(f"T_0^{n} = {product.text} = [R p; 0 1]",
                  r"T_0^{%d} = %s = \begin{bmatrix} R & p \\ 0 & 1 \end{bmatrix}" % (n, product.latex)),
             ", ", Math("R = [r_ij]", r"R = [r_{ij}]"), ", ", Math("p = [p_x; p_y; p_z]", r"p = [p_x\ p_y\ p_z]^T"),
             ", element by element:"]
    d.matrix("T", lhs, T, chain=[product], element=_T_element, rows=3, intro=intro)


def _tip_math(text_prefix, latex_prefix, tip):
    """``T_0^tip`` / ``J_tip``: a symbol with a link's name as its index."""
    name = one_line(tip)
    return Math(text_prefix + name, latex_prefix + r"{\mathrm{%s}}" % latex_escape(name))


def _branch_pose(d, tip):
    """``T_0^tip`` of one tool frame of a tree: the A_i along its chain, then the frame's constant offset."""
    r = d.robot
    chain = r.ancestors(r.link(tip).joint)
    product = Math(" ".join(f"A_{i + 1}" for i in chain) + f" T_{one_line(tip)}",
                   " ".join(f"A_{{{i + 1}}}" for i in chain) + r"\, T_{\mathrm{%s}}" % latex_escape(one_line(tip)))
    pose = bounded_pose(d, tip)
    if pose is None:
        skipped(d, f"T[{tip}]", _tip_math("T_0^", "T_0^", tip), "its elements together expand to more")
        return
    T = d.shown(f"T[{tip}]", lambda: pose)
    d.add(Para([f"The pose of {one_line(tip)} in the base frame:"]))
    d.matrix(f"T[{tip}]", _tip_math("T_0^", "T_0^", tip), T, chain=[product], element=_T_element, rows=3,
             name=f"T_{one_line(tip)}")


def wrist(d):
    """A spherical wrist (DH, modified DH): the wrist centre and the blocks ``R_0^3``, ``R_3^6``."""
    from ..kinematics.wrist import spherical_wrist
    r, n = d.robot, d.robot.n
    if r.convention not in (Convention.DH, Convention.MDH) or n < 4:
        return
    found = spherical_wrist(r)
    if found is None:
        return
    k, m = found                                    # first wrist joint (0-based), frame of the centre
    frames = r.frames(numeric=d.o.numeric)
    A = r.link_transforms(numeric=d.o.numeric)
    pc = d.shown("wrist_centre", lambda: frames[m - 1][:3, 3])
    R0k = d.shown(f"R_0^{k}", lambda: frames[k - 1][:3, :3])
    rest = sp.eye(4)
    for i in range(k, n):
        rest = rest * A[i]
    rest = rest * (r.tool if r.tool != sp.eye(4) else sp.eye(4))
    Rkn = d.shown(f"R_{k}^{n}", lambda: rest[:3, :3])
    joints = f"{k + 1}, {k + 2} and {k + 3}"
    d.add(Para([f"A spherical wrist: the axes of joints {joints} meet at the origin of frame {m}, the wrist "
                "centre ", Math("p_c", "p_c"), " (the first three joints place it, the last three orient the tool):"]))
    d.add(Equation(Math(f"p_c = o_{m}", f"p_c = o_{{{m}}}"), pc, key="wrist_centre"))
    base = "" if r.base == sp.eye(4) else " (after T_base)"
    d.add(Para(["The rotation ", Math(f"R_0^{n} = R_0^{k} R_{k}^{n}", f"R_0^{{{n}}} = R_0^{{{k}}} R_{{{k}}}^{{{n}}}"),
                f"{base} in its two blocks:"]))
    d.matrix(f"R_0^{k}", Math(f"R_0^{k}", f"R_0^{{{k}}}"), R0k, name=f"(R_0^{k})")
    d.matrix(f"R_{k}^{n}", Math(f"R_{k}^{n}", f"R_{{{k}}}^{{{n}}}"), Rkn, name=f"(R_{k}^{n})")


# ----------------------------------------------------------------------------- J
def build_J(d):
    r = d.robot
    d.heading("Jacobian")
    d.add(Para(["The geometric Jacobian in the base frame, rows [v; ω] (velocity of the tool origin "
                "and angular velocity, base axes): ",
                Math("[v; ω] = J(q) q̇", r"\begin{bmatrix} v \\ \omega \end{bmatrix} = J(q)\,\dot q"), "."]))
    if len(r.tips) > 1:
        for tip in r.tips:
            if bounded_pose(d, tip) is None:        # J's first rows are as large as the pose's position
                skipped(d, f"J[{tip}]", _tip_math("J_", "J_", tip), "so is the pose it differentiates")
                continue
            J = d.shown(f"J[{tip}]", lambda tip=tip: r.jacobian("base", numeric=d.o.numeric, link=tip))
            d.add(Para([f"The Jacobian of {one_line(tip)} (its columns for the joints that do not move it are zero):"]))
            d.matrix(f"J[{tip}]", _tip_math("J_", "J_", tip), J, name=f"J_{one_line(tip)}")
        return
    if bounded_pose(d) is None:
        skipped(d, "J", Math("J", "J"), "so is the pose it differentiates")
        return
    J = d.shown("J", lambda: r.jacobian("base", numeric=d.o.numeric))
    d.matrix("J", Math("J", "J"), J)


# ----------------------------------------------------------------------------- det J
def build_det(d):
    r, n = d.robot, d.robot.n
    if "J" not in d.doc.data.get("sections", []):
        d.heading("Jacobian")
    if len(r.tips) > 1:
        d.add(Para(["A tree has a Jacobian per tool frame and no square determinant of the whole; each branch "
                    "is singular where the rank of its Jacobian drops."]))
        return
    rows = r.task_rows()
    if rows is None or len(rows) < n:
        m = len(rows) if rows else "?"
        d.add(Para([f"The Jacobian has rank at most {m} < n = {n}: the arm is redundant in its "
                    "task space and has no square determinant. It is singular where its rank "
                    f"drops below {m}, i.e. where the manipulability ",
                    Math("w = √det(J Jᵀ)", r"w = \sqrt{\det(J J^{T})}"), " vanishes."]))
        return
    rows = rows[:n]
    if bounded_pose(d) is None:
        skipped(d, "detJ", Math("det J", r"\det J"), "so is the pose its Jacobian differentiates")
        return
    names = ["v_x", "v_y", "v_z", "ω_x", "ω_y", "ω_z"]
    latex_names = ["v_x", "v_y", "v_z", r"\omega_x", r"\omega_y", r"\omega_z"]
    det, blocks = d.memo("detJ", lambda: _det(d, rows))
    task = [] if len(rows) == 6 else [" (the rows ", Math(", ".join(names[i] for i in rows),
                                                           ", ".join(latex_names[i] for i in rows)), " of J)"]
    if det is None:
        d.add(Para([Math("det J", r"\det J"), ", the determinant of the square task part", *task,
                    f", is over the size budget ({d.o.budget} terms; raise it with --budget)."]))
        return
    if blocks is None:
        d.add(Para(["The determinant of the square task part", *task, ":"]),
              Equation(Math("det J", r"\det J"), det, key="detJ"))
    else:
        A, B = blocks
        product = Math(f"({text(A, d.notation)}) ({text(B, d.notation)})",
                       r"\left(%s\right) \left(%s\right)" % (latex(A, d.notation), latex(B, d.notation)))
        d.add(Para(["At the wrist centre the Jacobian is block triangular (the wrist joints do not move the "
                    "wrist centre), so its determinant is that of the arm block ", Math("J_11", "J_{11}"),
                    " times that of the wrist block ", Math("J_22", "J_{22}"), ":"]),
              Equation(Math("det J", r"\det J"),
                       [Math("det J_11 det J_22", r"\det J_{11} \det J_{22}"), product, det], key="detJ"))
    if det == 0:
        d.add(Para(["det J vanishes identically: the arm is singular everywhere."]))
        return
    sing = _singular(d, det)
    items = []
    for factor, sols in sing.items():
        item = [factor, " = 0"]
        if sols and not factor.is_Symbol:
            item.append(": ")
            for k, s in enumerate(sols):
                (qi, v), = s.items()
                item += [sp.Eq(qi, v, evaluate=False)]
                if k < len(sols) - 1:
                    item.append(" or ")
        meaning = _meaning(d, factor)
        if meaning:
            item.append(f" ({meaning})")
        items.append(item)
    if items:
        d.add(Para(["Singular configurations (", Math("det J = 0", r"\det J = 0"), "):"]), Bullets(items))
    else:
        d.add(Para(["det J does not depend on the joint variables: no singular configurations."]))


def _det(d, rows):
    """``(det J, wrist blocks or None)``; ``(None, None)`` over the budget. det J with a spherical
    wrist from the two 3x3 blocks of the Jacobian at the wrist centre (block triangular there:
    det J = det J_11 det J_22, Spong); else from the printer's factored determinant -- both within
    the budget of terms (``theta: 10**100*a1`` made SymPy's trigsimp of det J run for minutes)."""
    from ..printing.trig import factored_determinant
    from ..printing.trigpoly import TooLarge
    try:
        return _det_within(d, rows, factored_determinant)
    except TooLarge:
        return None, None


def _det_within(d, rows, factored_determinant):
    r = d.robot      # every route is bounded by the budget (SymPy's simplify/trigsimp of det J is not)
    J = clean(r.jacobian("base", numeric=d.o.numeric))
    if sum(d.form(x).size for x in J) > d.o.budget:
        return None, None
    blocks = _wrist_blocks(d, J, rows)
    if blocks is not None:
        A, B = (clean(factored_determinant(X, max_terms=d.o.budget)) for X in blocks)
        return sp.factor(A * B), (A, B)
    return clean(factored_determinant(J.extract(list(rows), list(range(r.n))), max_terms=d.o.budget)), None


def _wrist_blocks(d, J, rows):
    """``(J_11, J_22)`` of the Jacobian moved to the wrist centre of a 6-joint spherical-wrist arm,
    when its upper-right block is zero there; else None."""
    from ..kinematics.wrist import spherical_wrist
    r = d.robot
    if r.n != 6 or list(rows) != list(range(6)) or r.convention not in (Convention.DH, Convention.MDH):
        return None
    found = spherical_wrist(r)
    if found is None or found[0] != 3:
        return None
    frames = r.frames(numeric=d.o.numeric)
    arm = (frames[-1][:3, 3] - frames[found[1] - 1][:3, 3]).applyfunc(clean)
    Jc = sp.Matrix(J)
    for i in range(6):
        Jc[0:3, i] = J[0:3, i] - J[3:6, i].cross(arm)      # v at the wrist centre: v - ω × (p - p_c)
    if any(d.form(x).value != 0 for x in Jc[0:3, 3:6]):
        return None
    return Jc[0:3, 0:3], Jc[3:6, 3:6]


def _singular(d, det):
    """``{factor: [{q_i: value}]}``; factors too big to solve in closed form are listed unsolved."""
    from .. import kinematics as kin
    q = list(d.robot.q)
    out = {}
    _, factors = sp.factor_list(det)
    for f, _ in factors:
        f = clean(f)
        if not (f.free_symbols & set(q)):
            continue
        if len(f.free_symbols & set(q)) == 1 and sp.count_ops(f) <= 12:
            out.update(kin.singular_configurations(f, q))
        else:
            out[f] = []
    return out


def _meaning(d, factor):
    """A name for the common singular factors of planar/elbow arms."""
    from .. import kinematics as kin
    r = d.robot
    syms = factor.free_symbols & set(r.q)
    if len(syms) == 1 and isinstance(factor, sp.sin):
        q = next(iter(syms))
        k = list(r.q).index(q)
        if r.coordinates[k].type is JointType.REVOLUTE:
            return f"joint {k + 1} at 0 or π: the links or axes on either side of it line up"
    if len(syms) == 1:
        q = next(iter(syms))
        k = list(r.q).index(q)
        if r.coordinates[k].type is JointType.PRISMATIC and factor == q:
            return f"joint {k + 1} fully retracted"
        if r.coordinates[k].type is JointType.REVOLUTE and kin.first_harmonic(factor, q) is not None:
            return f"joint {k + 1} where the links on either side of it line up: stretched out or folded back"
    if len(syms) > 1:
        found = kin.singular_plane(r, factor)
        if found is not None:
            k, same, joints = found
            shared = f", the same point as that of frame{'s' if len(same) > 1 else ''} " + \
                ", ".join(map(str, same[:-1])) + (" and " if len(same) > 1 else "") + str(same[-1]) + "," if same else ""
            axes = ", ".join(map(str, joints[:-1])) + f" and {joints[-1]}"
            text = f"the origin of frame {k}{shared} lies in the plane of the axes of joints {axes}"
            return text + (": the shoulder singularity" if joints[0] == 1 else "")
    return ""


sections.register(sections.Section("table", "the joint table", build_table, "fk", aliases=("dh",)))
sections.register(sections.Section("A", "the link transforms A_i", build_A, "fk"))
sections.register(sections.Section("T", "the tool pose T_0^n", build_T, "fk", aliases=("fk_pose",)))
sections.register(sections.Section("J", "the Jacobian J(q)", build_J, "jacobian"))
sections.register(sections.Section("det", "det J and the singular configurations", build_det, "jacobian"))
