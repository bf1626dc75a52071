"""The textbook derivation of one robot as a :class:`~symkin.printing.Document` (what ``symkin derive`` prints).

Sections: ``fk`` the joint table, each ``A_i`` and ``T_0^n``; ``jacobian`` the Jacobian, ``det J``
factored and the singular configurations; ``dynamics`` ``M``, ``C``, ``g`` and the equations of
motion.

Big arms never hang: every simplification runs under a time budget and falls back to the
unsimplified form; entries that are still too long are elided, the per-joint factors and the
recursive definitions are printed instead, and the output says that the full entries are in
the generated code (``symkin export``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import sympy as sp

from ..symbolic import as_expr
from ..model import Convention, JointType
from .. import printing as P
from .document import Bullets, Document, Elided, Equation, Heading, Legend, Math, Para, Table

@dataclass
class Options:
    shorthand: bool = True
    numeric: bool = False
    joint_symbols: str = "spec"      # spec | textbook (θ_i, d_i) | q
    entry_budget: float = 2.0        # seconds of simplification per expression
    section_budget: float = 8.0      # seconds of simplification (and symbolic dynamics) per section
    max_entry_ops: int = 80          # longer entries are elided from printed matrices
    max_simplify_ops: int = 3000     # larger expressions are not simplified at all
    timings: dict = field(default_factory=dict)

    def set_budget(self, seconds: float):
        """``--budget``: ``seconds`` per section; each entry gets a quarter of it (at least 2 s)."""
        self.section_budget = seconds
        self.entry_budget = min(max(2.0, seconds / 4), seconds)


EXPORT_HINT = "symkin export {name} --out DIR"


class Derivation:
    """Builds the :class:`~symkin.printing.Document` of one robot."""

    def __init__(self, robot, options: Options):
        self.robot = robot
        self.o = options
        self.notation = P.Notation(robot, shorthand=options.shorthand, joint_symbols=options.joint_symbols)
        self.collect = sorted(robot.parameters, key=str)
        self.elided_any = False
        self.doc = Document(f"{robot.name}: symbolic kinematics and dynamics")
        self.fk_too_long = False

    # -- helpers ---------------------------------------------------------------
    def simplify(self, expr, deadline):
        """Simplify within the section's ``deadline`` (a perf_counter time); raw when out of time."""
        expr = chop(expr)
        left = deadline - time.perf_counter()
        if left <= 0.05:
            return P.Simplified(expr, False)
        r = P.simplify(expr, min(self.o.entry_budget, left), self.collect, self.o.max_simplify_ops)
        r.value = chop_roundoff(r.value, largest_number(expr))   # round-off of cancelled float terms
        return r

    def simplify_matrix(self, M, deadline):
        out = sp.zeros(*M.shape)
        complete = True
        for i in range(M.rows):
            for j in range(M.cols):
                r = self.simplify(M[i, j], deadline)
                out[i, j] = r.value
                complete &= r.complete
        return out, complete

    def elide(self, M):
        """Replace entries longer than ``max_entry_ops`` by ``⋯``; return (matrix, how many)."""
        out = sp.Matrix(M)
        count = 0
        for i in range(M.rows):
            for j in range(M.cols):
                if sp.count_ops(M[i, j]) > self.o.max_entry_ops:
                    out[i, j] = Elided()
                    count += 1
        if count:
            self.elided_any = True
        return out, count

    def export_note(self, what):
        return Para([f"{what}: the full entries are in the generated code "
                     f"(`{EXPORT_HINT.format(name=self.robot.name)}`, or robot.function(...) in Python)."])

    # -- header ----------------------------------------------------------------
    def header(self):
        r = self.robot
        conv = {Convention.DH: "standard Denavit-Hartenberg (Spong)",
                Convention.MDH: "modified Denavit-Hartenberg (Craig)",
                Convention.POE: "product of exponentials (space-frame screws)",
                Convention.URDF: "URDF joints", Convention.MJCF: "MJCF (MuJoCo) joints"}[r.convention]
        parts = [f"{r.n} joints, {conv}. Joint variables: "]
        for k, q in enumerate(r.q):
            parts += [q, ", " if k < r.n - 1 else "."]
        self.doc.add(Para(parts))
        self.model_notes()
        if r.parameters:
            valued = [(s, v) for s, v in r.parameters.items() if v is not None]
            free = [s for s, v in r.parameters.items() if v is None]
            parts = ["Parameters"]
            if valued:
                parts.append(", substituted: " if self.o.numeric else ", kept as symbols (the spec's values: ")
                for k, (s, v) in enumerate(valued):
                    parts += [sp.Eq(s, sp.Float(v), evaluate=False), ", " if k < len(valued) - 1 else ""]
            if valued and not self.o.numeric:
                parts.append(")")
            if free:
                parts.append("; without a value: " if valued else " without a value: ")
                for k, s in enumerate(free):
                    parts += [s, ", " if k < len(free) - 1 else ""]
            parts.append(".")
            self.doc.add(Para(parts))
        self.doc.add(Legend())

    def model_notes(self):
        """A tree's tool frames, mimic joints and what the loader decided (locks, --drop-below-tip)."""
        r = self.robot
        if len(r.tips) > 1:
            self.doc.add(Para([f"A tree with {len(r.tips)} tool frames: {', '.join(r.tips)}; each joint's "
                               "transform A_i starts at the link of its parent joint."]))
        for j in r.joints:
            if j.mimic is not None:
                master = sp.Symbol(r.joints[j.mimic.master].name, real=True)
                self.doc.add(Para([f"Joint {j.name} follows {r.joints[j.mimic.master].name} (mimic): ",
                                   sp.Eq(sp.Symbol(j.name, real=True), j.mimic.multiplier * master + j.mimic.offset,
                                         evaluate=False), "."]))
        for note in r.notes:
            self.doc.add(Para([note[0].upper() + note[1:] + "."]))

    # -- the joint table -------------------------------------------------------
    def table(self):
        r = self.robot
        joints = r.joints
        q = list(r.q)
        if r.convention in (Convention.DH, Convention.MDH) and all("a" in j.table for j in joints):
            mdh = r.convention is Convention.MDH
            if mdh:
                header = ["i", Math("α_{i-1}", r"\alpha_{i-1}"), Math("a_{i-1}", r"a_{i-1}"),
                          Math("d_i", "d_i"), Math("θ_i", r"\theta_i")]
            else:
                header = ["i", Math("a_i", "a_i"), Math("α_i", r"\alpha_i"), Math("d_i", "d_i"),
                          Math("θ_i", r"\theta_i")]
            rows = []
            for k, j in enumerate(joints):
                t = j.table
                theta, d = t["theta"], t["d"]
                if j.type is JointType.REVOLUTE:
                    theta = q[k] + theta
                else:
                    d = d + q[k]
                a, alpha = self.value(t["a"]), self.value(t["alpha"])
                cells = [alpha, a] if mdh else [a, alpha]
                rows.append([str(k + 1)] + cells + [self.value(d), self.value(theta)])
            self.doc.add(Heading("Denavit-Hartenberg table" + (" (modified, Craig)" if mdh else "")),
                         Table(header, rows))
            if mdh:
                self.doc.add(Para(["Each ", Math("A_i = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)",
                                                 r"A_i = R_x(\alpha_{i-1})\, T_x(a_{i-1})\, R_z(\theta_i)\, T_z(d_i)"), "."]))
            else:
                self.doc.add(Para(["Each ", Math("A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)",
                                                 r"A_i = R_z(\theta_i)\, T_z(d_i)\, T_x(a_i)\, R_x(\alpha_i)"), "."]))
        elif r.convention is Convention.POE:
            header = ["i", "joint", "type", Math("ω_i", r"\omega_i"), Math("q_i", r"q_i"), Math("h_i", "h_i"),
                      Math("ξ_i = [v; ω]", r"\xi_i = [v;\ \omega]")]
            rows = []
            for k, j in enumerate(joints):
                t = j.table
                rows.append([str(k + 1), P.one_line(j.name), j.type.value, self.value(sp.Matrix(t.get("axis", j.axis)).T),
                             self.value(sp.Matrix(t["point"]).T) if "point" in t else "-",
                             self.value(t.get("pitch", 0)) if j.type is not JointType.PRISMATIC else "∞",
                             self.value(j.twist.T)])
            self.doc.add(Heading("Screw axes (space frame, at q = 0)"), Table(header, rows))
        else:
            header = ["i", "joint", "type", "origin xyz", "origin rpy", "axis"]
            rows = []
            for k, j in enumerate(joints):
                t = j.table
                rows.append([str(k + 1), P.one_line(j.name), t.get("urdf_type", j.type.value),
                             self.value(sp.Matrix(t["xyz"]).T) if "xyz" in t else "-",
                             self.value(sp.Matrix(t["rpy"]).T) if "rpy" in t else "-",
                             self.value(sp.Matrix(t.get("axis", list(j.axis))).T)])
            self.doc.add(Heading("Joints"), Table(header, rows))

    def value(self, x):
        x = as_expr(x) if not isinstance(x, sp.MatrixBase) else x
        if self.o.numeric:
            x = x.subs(self.robot.parameter_values)
        return x

    # -- forward kinematics ----------------------------------------------------
    def fk(self):
        r = self.robot
        t0 = time.perf_counter()
        deadline = t0 + self.o.section_budget
        self.table()
        poe = r.convention is Convention.POE
        self.doc.add(Heading("Forward kinematics"))
        A = r.link_transforms(numeric=self.o.numeric)
        for k, Ak in enumerate(A):
            i = k + 1
            Ak_s, _ = self.simplify_matrix(Ak, deadline)
            Ak_s, _ = self.elide(Ak_s)
            lhs = Math(f"e^([ξ_{i}] q_{i})", r"e^{[\xi_{%d}]\, q_{%d}}" % (i, i)) if poe else \
                Math(f"A_{i}", f"A_{{{i}}}")
            self.doc.add(Equation(lhs, Ak_s))
        if len(r.tips) > 1:
            for tip in r.tips:
                self.branch_pose(tip, deadline)
            self.o.timings["fk"] = time.perf_counter() - t0
            return
        T = r.forward_kinematics(numeric=self.o.numeric)
        n = r.n
        product_text = " ".join(f"A_{i}" for i in range(1, n + 1)) if n <= 4 else f"A_1 A_2 ⋯ A_{n}"
        product_latex = " ".join(f"A_{{{i}}}" for i in range(1, n + 1)) if n <= 4 else f"A_1 A_2 \\cdots A_{{{n}}}"
        if poe:
            product_text = " ".join(f"e^([ξ_{i}] q_{i})" for i in range(1, n + 1)) + " M"
            product_latex = " ".join(r"e^{[\xi_{%d}] q_{%d}}" % (i, i) for i in range(1, n + 1)) + " M"
        base_id = r.base == sp.eye(4)
        tool_id = r.tool == sp.eye(4) or poe
        if not base_id:
            product_text, product_latex = "T_base " + product_text, r"T_{\mathrm{base}}\," + product_latex
        if not tool_id:
            product_text, product_latex = product_text + " T_tool", product_latex + r"\, T_{\mathrm{tool}}"
        if not base_id:
            self.doc.add(Equation(Math("T_base", r"T_{\mathrm{base}}"), self.value(r.base)))
        if not tool_id:
            self.doc.add(Equation(Math("T_tool", r"T_{\mathrm{tool}}"), self.value(r.tool)))
        if poe:
            self.doc.add(Equation(Math("M", "M"), self.value(r.tool)))
        Ts, complete = self.simplify_matrix(T, deadline)
        Ts_shown, elided = self.elide(Ts)
        lhs = Math(f"T_0^{n}", f"T_0^{{{n}}}")
        self.doc.add(Para(["The pose of the tool in the base frame:"]),
                     Equation(lhs, [Math(product_text, product_latex), Ts_shown]))
        if elided:
            self.fk_too_long = True
            self.doc.add(Para([f"{elided} of the 16 entries are too long to print ({'simplified' if complete else 'unsimplified: the simplification ran out of time'}); "
                               "they follow from the recursion "]),
                         Equation(Math("T_0^i", "T_0^{i}"), Math("T_0^(i-1) A_i,  T_0^0 = I", r"T_0^{i-1} A_i,\quad T_0^0 = I")),
                         self.export_note("T_0^n"))
        self.o.timings["fk"] = time.perf_counter() - t0

    def branch_pose(self, tip, deadline):
        """``T_0^tip`` of one tool frame of a tree: the A_i along its chain, then its constant offset."""
        r = self.robot
        chain = r.ancestors(r.link(tip).joint)
        product = " ".join(f"A_{i + 1}" for i in chain) + " T_" + tip
        T, _ = self.simplify_matrix(r.forward_kinematics(numeric=self.o.numeric, link=tip), deadline)
        shown, elided = self.elide(T)
        self.doc.add(Para([f"The pose of {tip}:"]),
                     Equation(Math(f"T_0^{tip}", r"T_0^{\mathrm{%s}}" % P.one_line(tip).replace("_", r"\_")),
                              [Math(product, product), shown]))
        if elided:
            self.fk_too_long = True

    # -- Jacobian --------------------------------------------------------------
    def jacobian(self):
        r = self.robot
        t0 = time.perf_counter()
        deadline = t0 + self.o.section_budget
        self.doc.add(Heading("Jacobian"))
        if len(r.tips) > 1:
            for tip in r.tips:
                J, _ = self.simplify_matrix(r.jacobian("base", numeric=self.o.numeric, link=tip), deadline)
                shown, _ = self.elide(J)
                self.doc.add(Para([f"The geometric Jacobian of {tip} in the base frame, rows [v; ω]:"]),
                             Equation(Math(f"J_{tip}", r"J_{\mathrm{%s}}" % P.one_line(tip).replace("_", r"\_")),
                                      shown))
            self.o.timings["jacobian"] = time.perf_counter() - t0
            return
        self.doc.add(Para(["The geometric Jacobian in the base frame, rows [v; ω] (velocity of the tool origin "
                           "and angular velocity, base axes): ",
                           Math("[v; ω] = J(q) q̇", r"\begin{bmatrix} v \\ \omega \end{bmatrix} = J(q)\,\dot q"), "."]))
        J = r.jacobian("base", numeric=self.o.numeric)
        Js, complete = self.simplify_matrix(J, deadline)
        shown, elided = self.elide(Js)
        self.doc.add(Equation(Math("J", "J"), shown))
        if elided:
            self.doc.add(Para([f"{elided} entries are too long to print. Column i is "]),
                         Bullets([[Math("J_i = [z_i × (p − p_i); z_i]", r"J_i = \begin{bmatrix} z_i \times (p - p_i) \\ z_i \end{bmatrix}"),
                                   " for a revolute joint,"],
                                  [Math("J_i = [z_i; 0]", r"J_i = \begin{bmatrix} z_i \\ 0 \end{bmatrix}"),
                                   " for a prismatic joint,"]]),
                         Para(["with z_i the axis of joint i and p_i a point on it (for DH: z_{i-1} and o_{i-1}, "
                               "the third and fourth columns of T_0^{i-1}) and p the tool origin, in base coordinates."]),
                         self.export_note("J"))
        self.determinant(Js, deadline)
        self.o.timings["jacobian"] = time.perf_counter() - t0

    def determinant(self, Js, deadline):
        r = self.robot
        n = r.n
        rows = r.task_rows()
        if rows is None or len(rows) < n:
            m = len(rows) if rows else "?"
            self.doc.add(Para([f"The Jacobian has rank at most {m} < n = {n}: the arm is redundant in its "
                               "task space and has no square determinant. It is singular where its rank "
                               f"drops below {m}, i.e. where the manipulability ",
                               Math("w = √det(J Jᵀ)", r"w = \sqrt{\det(J J^{T})}"), " vanishes."]))
            return
        rows = rows[:n]
        names = ["v_x", "v_y", "v_z", "ω_x", "ω_y", "ω_z"]
        det = None
        left = deadline - time.perf_counter()
        if left > 0.1:
            ok, det = P.run_within(left, self._det, Js, rows)
            if not ok:
                det = None
        task = "" if len(rows) == 6 else (" (the rows " + ", ".join(names[i] for i in rows) + " of J)")
        if det is None:
            self.doc.add(Para([f"det J{task}: no closed form within the time budget "
                               f"({self.o.section_budget:g} s per section; raise it with --budget)."]))
            return
        lhs = Math("det J", r"\det J")
        self.doc.add(Para([f"The determinant of the square task part{task}:"]), Equation(lhs, det))
        if det == 0:
            self.doc.add(Para(["det J vanishes identically: the arm is singular everywhere."]))
            return
        left = deadline - time.perf_counter()
        ok, sing = P.run_within(max(left, 3.0), self._singular, det)
        if not ok or sing is None:
            self.doc.add(Para(["(The singular configurations were not solved for within the time budget.)"]))
            return
        items = []
        for factor, sols in sing.items():
            item = [chop(factor), " = 0"]
            if sols and not factor.is_Symbol:
                item.append(": ")
                for k, s in enumerate(sols):
                    (qi, v), = s.items()
                    item += [sp.Eq(qi, v, evaluate=False)]
                    if k < len(sols) - 1:
                        item.append(" or ")
            meaning = self._meaning(factor)
            if meaning:
                item.append(f" ({meaning})")
            items.append(item)
        if items:
            self.doc.add(Para(["Singular configurations (det J = 0):"]), Bullets(items))
        else:
            self.doc.add(Para(["det J does not depend on the joint variables: no singular configurations."]))

    def _det(self, Js, rows):
        """det J: first the robot's own (factored) determinant, then the printer's collapse."""
        r = self.robot
        if r.n <= 3:
            try:
                return r.jacobian_determinant(rows=rows, numeric=self.o.numeric)
            except (ValueError, NotImplementedError):
                pass
        J = chop(r.jacobian("base", numeric=self.o.numeric))
        return chop(P.factored_determinant(J.extract(list(rows), list(range(r.n))),
                                           budget=max(3.0, self.o.entry_budget)))

    def _singular(self, det):
        """``{factor: [{q_i: value}]}``; factors too big to solve in closed form are listed unsolved."""
        from .. import kinematics as kin
        q = list(self.robot.q)
        out = {}
        _, factors = sp.factor_list(det)
        for f, _ in factors:
            if not (f.free_symbols & set(q)):
                continue
            if len(f.free_symbols & set(q)) == 1 and sp.count_ops(f) <= 12:
                out.update(kin.singular_configurations(f, q))
            else:
                out[f] = []
        return out

    def _meaning(self, factor):
        """A name for the common singular factors of planar/elbow arms."""
        from .. import kinematics as kin
        r = self.robot
        syms = factor.free_symbols & set(r.q)
        if len(syms) == 1 and isinstance(factor, sp.sin):
            q = next(iter(syms))
            k = list(r.q).index(q)
            if r.joints[k].type is JointType.REVOLUTE:
                return f"joint {k + 1} at 0 or π: the links or axes on either side of it line up"
        if len(syms) == 1:
            q = next(iter(syms))
            k = list(r.q).index(q)
            if r.joints[k].type is JointType.PRISMATIC and factor == q:
                return f"joint {k + 1} fully retracted"
            if r.joints[k].type is JointType.REVOLUTE and kin.first_harmonic(factor, q) is not None:
                # A s_k + B c_k = 0: the offset link after joint k points along the link before it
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

    # -- dynamics --------------------------------------------------------------
    def dynamics(self):
        r = self.robot
        t0 = time.perf_counter()
        deadline = t0 + self.o.section_budget
        self.doc.add(Heading("Dynamics"))
        self.doc.add(Para(["The equations of motion ",
                           Math("M(q) q̈ + C(q, q̇) q̇ + g(q) + τ_f(q̇) = τ",
                                r"M(q)\,\ddot q + C(q,\dot q)\,\dot q + g(q) + \tau_f(\dot q) = \tau"),
                           ", with C from the Christoffel symbols of M (so Ṁ − 2C is skew-symmetric) and gravity ",
                           self.value(r.gravity.T), " in the base frame."]))
        self.inertial_table()
        definitions = self.dynamics_definitions()
        if self.fk_too_long or r.n >= 7:
            self.doc.add(Para(["The closed-form entries of M, C and g of this arm would run for pages; "
                               "they follow from the definitions"]), *definitions,
                         self.export_note("M, C, g"))
            self.o.timings["dynamics"] = time.perf_counter() - t0
            return
        numeric = self.o.numeric
        ok, M = P.run_within(max(deadline - time.perf_counter(), 0.1), r.mass_matrix, numeric=numeric)
        results = {}
        if ok:
            results["M"] = M
            ok, g = P.run_within(max(deadline - time.perf_counter(), 0.1), r.gravity_vector, numeric=numeric)
            if ok:
                results["g"] = g
                ok, C = P.run_within(max(deadline - time.perf_counter(), 0.1), r.coriolis_matrix, numeric=numeric)
                if ok:
                    results["C"] = C
        if len(results) < 3:
            self.doc.add(Para([f"The symbolic {', '.join(x for x in 'MgC' if x not in results)} did not finish "
                               f"within the time budget ({self.o.section_budget:g} s; raise it with --budget); "
                               "the definitions:"]), *definitions, self.export_note("M, C, g"))
        shown = {}
        for name in ("M", "C", "g"):
            if name not in results:
                continue
            shown[name], _ = self.simplify_matrix(sp.Matrix(results[name]), deadline)
        any_elided = False
        labels = {"M": Math("M(q)", "M(q)"), "C": Math("C(q, q̇)", r"C(q, \dot q)"), "g": Math("g(q)", "g(q)")}
        for name, val in shown.items():
            disp, el = self.elide(val)
            any_elided |= bool(el)
            self.doc.add(Equation(labels[name], disp))
            if name == "C" and not el and r.n <= 3:
                self.christoffel(deadline)
        ok, fr = P.run_within(1.0, r.friction_torque, numeric=numeric)
        if ok and fr is not None and any(x != 0 for x in sp.Matrix(fr)):
            self.doc.add(Equation(Math("τ_f(q̇)", r"\tau_f(\dot q)"), sp.Matrix(fr)))
        else:
            fr = None
        if any_elided:
            self.doc.add(Para(["Entries shown as ⋯ are too long to print; the definitions:"]), *definitions,
                         self.export_note("M, C, g"))
        elif len(shown) == 3:
            self.equations_of_motion(shown, fr)
        self.o.timings["dynamics"] = time.perf_counter() - t0

    def christoffel(self, deadline):
        """The nonzero Christoffel symbols ``c_ijk`` (``j <= k``) of a small arm."""
        left = deadline - time.perf_counter()
        ok, c = P.run_within(max(left, 0.5), self.robot.christoffel_symbols, numeric=self.o.numeric)
        if not ok or c is None:
            return
        n = self.robot.n
        items = []
        for i in range(n):
            for j in range(n):
                for k in range(j, n):
                    v = self.simplify(c[i][j][k], deadline)
                    if v.value != 0:
                        items.append([Math(f"c_{i + 1}{j + 1}{k + 1} = ", "c_{%d%d%d} = " % (i + 1, j + 1, k + 1)),
                                      v.value])
        if items:
            self.doc.add(Para(["The nonzero Christoffel symbols ",
                               Math("c_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)",
                                    r"c_{ijk} = \tfrac{1}{2}\left(\frac{\partial M_{ij}}{\partial q_k} + "
                                    r"\frac{\partial M_{ik}}{\partial q_j} - \frac{\partial M_{jk}}{\partial q_i}\right)"),
                               " (symmetric in j, k; ", Math("C_ij = Σ_k c_ijk q̇_k", r"C_{ij} = \sum_k c_{ijk}\,\dot q_k"),
                               "):"]), Bullets(items))

    def equations_of_motion(self, shown, fr):
        r = self.robot
        n = r.n
        M, C, g = shown["M"], shown["C"], shown["g"]
        qd, qdd = r.qd, r.qdd
        items = []
        for i in range(n):
            terms = [(M[i, j], qdd[j]) for j in range(n)]
            Cq = P.tidy(sp.expand(sum((C[i, j] * qd[j] for j in range(n)), sp.Integer(0))), list(qd))
            terms.append((Cq, None))
            terms.append((g[i], None))
            if fr is not None:
                terms.append((sp.Matrix(fr)[i], None))
            if sum(sp.count_ops(c) for c, _ in terms) > 4 * self.o.max_entry_ops:
                items = None
                break
            items.append(Equation(Math(f"τ_{i + 1}", f"\\tau_{{{i + 1}}}"), P.Terms(terms)))
        self.doc.add(Heading("Equations of motion", 3))
        if items is None:
            self.doc.add(Para(["Row by row the equations are too long to print; in matrix form they are the "
                               "equation above with the M, C and g printed."]))
        else:
            self.doc.add(*items)

    def inertial_table(self):
        rows = []
        for k, j in enumerate(self.robot.joints):
            L = j.link
            if L.mass == 0 and j.motor_inertia == 0:
                continue
            I = L.inertia
            rows.append([str(k + 1), self.value(L.mass), self.value(L.com.T),
                         self.value(sp.Matrix([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]).T),
                         self.value(j.motor_inertia), self.value(j.gear_ratio)])
        if rows:
            self.doc.add(Table(["i", Math("m_i", "m_i"), Math("r_ci (link frame)", r"r_{c,i}"),
                                Math("I_xx I_yy I_zz I_xy I_xz I_yz", r"I_{xx}\ I_{yy}\ I_{zz}\ I_{xy}\ I_{xz}\ I_{yz}"),
                                Math("J_m", "J_m"), Math("r", "r")], rows))

    def dynamics_definitions(self):
        return [
            Equation(Math("M(q)", "M(q)"),
                     Math("Σ_i [ m_i J_v,iᵀ J_v,i + J_ω,iᵀ R_i I_i R_iᵀ J_ω,i ] + diag(r_i² J_m,i)",
                          r"\sum_i \left[ m_i J_{v,i}^T J_{v,i} + J_{\omega,i}^T R_i I_i R_i^T J_{\omega,i} \right]"
                          r" + \mathrm{diag}(r_i^2 J_{m,i})")),
            Equation(Math("c_ijk", "c_{ijk}"),
                     Math("½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i),  C_ij = Σ_k c_ijk q̇_k",
                          r"\frac{1}{2}\left(\frac{\partial M_{ij}}{\partial q_k} + \frac{\partial M_{ik}}{\partial q_j}"
                          r" - \frac{\partial M_{jk}}{\partial q_i}\right),\quad C_{ij} = \sum_k c_{ijk}\,\dot q_k")),
            Equation(Math("g_k(q)", "g_k(q)"),
                     Math("∂P/∂q_k,  P = −Σ_i m_i g_0ᵀ r_c,i(q)",
                          r"\frac{\partial P}{\partial q_k},\quad P = -\sum_i m_i\, g_0^T r_{c,i}(q)")),
            Para(["with J_v,i, J_ω,i the Jacobians of the centre of mass of link i, R_i its orientation and "
                  "r_c,i its centre of mass in the base frame, I_i its inertia about the centre of mass "
                  "in link axes, and g_0 the gravity vector."]),
        ]

    # -- all -------------------------------------------------------------------
    def build(self, sections):
        self.header()
        if "fk" in sections:
            self.fk()
        if "jacobian" in sections:
            self.jacobian()
        if "dynamics" in sections:
            if "fk" not in sections:
                self.fk_too_long = self._fk_is_long()
            self.dynamics()
        if self.elided_any:
            self.doc.add(Heading("Where the full entries are"),
                         Para([f"Entries printed as ⋯ were too long for the page. The full expressions are in "
                               f"the generated code: `{EXPORT_HINT.format(name=self.robot.name)}` "
                               "(C, Python, CasADi), or in Python robot.function(\"fk\"), "
                               "robot.function(\"jacobian\"), robot.function(\"M\"), ..."]))
        return self.doc

    def _fk_is_long(self):
        T = self.robot.forward_kinematics(numeric=self.o.numeric, link=self.robot.tips[0])
        return P.size(T) > 20 * self.o.max_entry_ops


def chop(expr, tol: float = 1e-9):
    """For display: floats within ``tol`` of zero become 0, floats equal to integers become integers
    (URDF ``rpy = pi/2`` gives ``cos = 6.1e-17`` and ``1.0``)."""
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: chop(e, tol))
    expr = as_expr(expr)
    floats = expr.atoms(sp.Float)
    if not floats:
        return expr
    reps = {}
    for f in floats:
        v = float(f)
        if abs(v) < tol:
            reps[f] = sp.Integer(0)
        elif abs(v - round(v)) < tol * max(1.0, abs(v)) and abs(v) < 1e6:
            reps[f] = sp.Integer(int(round(v)))
    return expr.xreplace(reps) if reps else expr


def chop_roundoff(expr, scale: float, rel: float = 1e-13):
    """Floats below ``rel * max(1, scale)`` become 0, ``scale`` being the largest number of the
    expression before it was simplified: what float terms that cancelled leave behind
    (``6.7e-16 c_4 s_5 ...``), far below any coefficient a robot's parameters produce."""
    floats = as_expr(expr).atoms(sp.Float)
    tol = rel * max(1.0, scale)
    reps = {f: sp.Integer(0) for f in floats if abs(float(f)) < tol}
    return expr.xreplace(reps) if reps else expr


def largest_number(expr) -> float:
    return max((abs(float(f)) for f in as_expr(expr).atoms(sp.Number) if f.is_finite), default=0.0)


def derive(robot, sections=("fk", "jacobian", "dynamics"), options: Options | None = None):
    """``(Document, Notation)`` for ``robot``; render with :func:`symkin.printing.render`."""
    d = Derivation(robot, options or Options())
    return d.build(list(sections)), d.notation
