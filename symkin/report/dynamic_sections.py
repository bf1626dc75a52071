"""The dynamic sections of ``symkin derive``: the link inertials, ``M(q)``, ``C(q, q̇)`` through its
Christoffel symbols, ``g(q)``, the friction and the equations of motion."""
from __future__ import annotations

import sympy as sp

from ..model import Memo
from ..printing.numbers import clean
from ..printing.trig import tidy
from . import sections
from .document import Bullets, Elements, Equation, Heading, Math, Para, Table, Terms

sections.add_group("dynamics", "M, C, g and the equations of motion")

LABELS = {"M": Math("M(q)", "M(q)"), "C": Math("C(q, q̇)", r"C(q, \dot q)"), "g": Math("g(q)", "g(q)")}


def _heading(d):
    """The "Dynamics" heading and the form of the equations, once, before the first dynamic section."""
    if not d.once("dynamics heading"):
        return
    r = d.robot
    d.heading("Dynamics")
    fric = r.has_friction
    d.add(Para(["The equations of motion ",
                Math("M(q) q̈ + C(q, q̇) q̇ + g(q)" + (" + τ_f(q̇)" if fric else "") + " = τ",
                     r"M(q)\,\ddot q + C(q,\dot q)\,\dot q + g(q)" + (r" + \tau_f(\dot q)" if fric else "")
                     + r" = \tau"),
                ", with C from the Christoffel symbols of M (so ", Math("Ṁ − 2C", r"\dot M - 2C"),
                " is skew-symmetric) and gravity ", _vector(d, clean(d.value(r.gravity))), " in the base frame."]))


def _vector(d, v):
    """A vector in prose: ``(0, 0, -9.81)``."""
    from ..printing.printers import latex, text
    return Math("(" + ", ".join(text(x, d.notation) for x in v) + ")",
                r"(" + r",\ ".join(latex(x, d.notation) for x in v) + ")")


def _M(d):
    return d.shown("M", lambda: d.robot.mass_matrix(numeric=d.o.numeric), group=True)


def _g(d):
    return d.shown("g", lambda: d.robot.gravity_vector(numeric=d.o.numeric), group=True)


# ----------------------------------------------------------------------------- inertials
def build_inertia(d):
    _heading(d)
    joints = d.robot.joints
    motors = any(j.motor_inertia != 0 for j in joints)
    rows = []
    for k, j in enumerate(joints):
        L = j.link
        if L.mass == 0 and j.motor_inertia == 0 and all(x == 0 for x in L.inertia):
            continue                    # a massless link with an inertia is listed: its inertia counts
        I = L.inertia
        rows.append([str(k + 1), clean(d.value(L.mass)), clean(d.value(L.com.T)),
                     clean(d.value(sp.Matrix([I[0, 0], I[1, 1], I[2, 2]]).T)),
                     clean(d.value(sp.Matrix([I[0, 1], I[0, 2], I[1, 2]]).T))]
                    + ([clean(d.value(j.motor_inertia)), clean(d.value(j.gear_ratio))] if motors else []))
    if not rows:
        return
    motor_text = [", and the motor's rotor inertia ", Math("J_m", "J_m"), " and gear ratio r (M gains ",
                  Math("r² J_m", "r^2 J_m"), " on its diagonal)"] if motors else []
    d.add(Para(["The links: mass, centre of mass ", Math("r_c", "r_c"), " in the link frame, the inertia about "
                "the centre of mass in link axes", *motor_text, ":"]))
    header = ["i", Math("m_i", "m_i"), Math("r_c", r"r_{c}"), Math("I_xx, I_yy, I_zz", r"I_{xx},\ I_{yy},\ I_{zz}"),
              Math("I_xy, I_xz, I_yz", r"I_{xy},\ I_{xz},\ I_{yz}")] + ([Math("J_m", "J_m"), "r"] if motors else [])
    if d.table_fits(header, rows):
        d.add(Table(header, rows))
        return
    first = [0, 1, 2] + ([5, 6] if motors else [])        # too wide for the page: two tables
    d.add(Table([header[c] for c in first], [[row[c] for c in first] for row in rows]),
          Table([header[c] for c in (0, 3, 4)], [[row[c] for c in (0, 3, 4)] for row in rows]))


# ----------------------------------------------------------------------------- M
def build_M(d):
    _heading(d)
    M = _M(d)
    d.matrix("M", LABELS["M"], M, name="M", symmetric=True)
    _fallback(d, "M")


# ----------------------------------------------------------------------------- C
def christoffel(d):
    """``{(i, j, k): c_ijk}`` (0-based, ``j <= k``) of the printed ``M``, non-zero ones, through the pipeline;
    ``None`` when their terms, all together, are over the budget."""
    def run():
        M, q, n = _M(d), list(d.robot.q), d.robot.n
        forms = d.forms("M")
        if forms is not None:          # an estimate first: far over the budget is not even computed
            def dt(a, b, k):
                return forms[a][b].derivative_terms(k)
            estimate = sum(dt(i, j, k) + dt(i, k, j) + dt(j, k, i)
                           for i in range(n) for j in range(n) for k in range(j, n))
            if estimate > d.o.budget:
                return None
        if d.constants is not None:
            d.simplifier.add_values(d.constants.symbol_values())
        # the printed M: its forms' value, or its print grouped into named constants (differentiate that)
        grouped = d.constants is not None
        dM = Memo(namespaces=None)
        total = 0
        out = {}
        for i in range(n):
            for j in range(n):
                for k in range(j, n):
                    e = (_diff(dM, M, i, j, q, k, forms, grouped) + _diff(dM, M, i, k, q, j, forms, grouped)
                         - _diff(dM, M, j, k, q, i, forms, grouped)) / 2
                    if e == 0:
                        continue
                    f = d.form(e)
                    if f.value == 0:
                        continue
                    total += f.length
                    if total > d.o.budget or not f.complete:
                        return None
                    out[(i, j, k)] = d.present(f)
        return out
    return d.memo("christoffel", run)


def coriolis(d):
    """``C(q, q̇)`` with ``C_ij = sum_k c_ijk q̇_k`` from :func:`christoffel` (recorded for the JSON output);
    ``None`` when the Christoffel symbols are over the budget."""
    def run():
        c = christoffel(d)
        if c is None:
            return None
        n, qd = d.robot.n, list(d.robot.qd)
        C = sp.Matrix(n, n, lambda i, j: sp.Add(*[c.get((i, min(j, k), max(j, k)), 0) * qd[k] for k in range(n)]))
        d.doc.data["quantities"]["C"] = C
        d.doc.data["quantities"]["christoffel"] = {str(_c_symbol(d, i, j, k)): v for (i, j, k), v in c.items()}
        return C
    return d.memo("coriolis", run)


def _diff(cache, M, a, b, q, k, forms=None, grouped=False):
    """``∂M_ab/∂q_k``: from the entry's printed form when there is one (:meth:`Form.derivative`, or
    :meth:`Form.grouped_derivative` of its print in named constants when ``grouped``), else by SymPy."""
    key = (min(a, b), max(a, b), k)

    def run():
        e = None
        if forms is not None:
            f = forms[a][b]
            e = f.grouped_derivative(k, q[k]) if grouped else f.derivative(k, q[k])
        return sp.diff(M[a, b], q[k]) if e is None else e
    return cache.get(key, run)


def _c_symbol(d, i, j, k):
    sep = "," if d.robot.n >= 10 else ""
    return sp.Symbol(f"c_{sep.join(str(x + 1) for x in (i, j, k))}", real=True)


def build_C(d):
    _heading(d)
    r, n = d.robot, d.robot.n
    c = christoffel(d)
    qd = list(r.qd)
    definition = Math("c_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)",
                      # slashed, not \frac: in running text a fraction's subscripts would be 5 pt
                      r"c_{ijk} = \tfrac{1}{2}\bigl(\partial M_{ij}/\partial q_k + "
                      r"\partial M_{ik}/\partial q_j - \partial M_{jk}/\partial q_i\bigr)")
    sum_def = Math("C_ij = Σ_k c_ijk q̇_k", r"C_{ij} = \sum_k c_{ijk}\,\dot q_k")
    displays = [Equation(Math("c_ijk", "c_{ijk}"),
                         Math("½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)",
                              r"\tfrac{1}{2}\left(\frac{\partial M_{ij}}{\partial q_k} + "
                              r"\frac{\partial M_{ik}}{\partial q_j} - \frac{\partial M_{jk}}{\partial q_i}\right)")),
                Equation(Math("C_ij", "C_{ij}"), Math("Σ_k c_ijk q̇_k", r"\sum_k c_{ijk}\,\dot q_k"))]
    if c is None:
        d.add(Para(["C follows from M above through its Christoffel symbols (symmetric in j, k):"]),
              *displays,
              Para([f"Printed, they would be over the size budget of {d.o.budget} terms (raise it with --budget)."]),
              d.export_note(LABELS["C"]))
        return

    def cijk(i, j, k):
        return c.get((i, min(j, k), max(j, k)), sp.Integer(0))
    C = coriolis(d)
    asked = set(getattr(d, "requested", ()))
    if not (d.o.christoffel or "christoffel" in asked):
        if "C" in asked or d.fits(C, "C(q, q̇)"):     # --section C, or a small arm: the matrix itself
            d.matrix("C", LABELS["C"], C.applyfunc(lambda e: d.present(d.form(e))), name="C")
        else:                        # the default: C q̇, one line per joint
            Cq = [d.present(d.form(sp.Add(*[C[i, j] * qd[j] for j in range(n)]))) for i in range(n)]
            d.add(Para(["The Coriolis and centrifugal terms ", Math("C(q, q̇) q̇", r"C(q,\dot q)\,\dot q"),
                        ", joint by joint (C from the Christoffel symbols ", definition, ", ", sum_def,
                        "; --christoffel prints them, --section C prints C):"]))
            items = [Equation(Math(f"(C q̇)_{i + 1}", r"(C\dot q)_{%d}" % (i + 1)), v, key=f"Cqd[{i + 1}]")
                     for i, v in enumerate(Cq) if v != 0]
            if items:
                d.add(Elements(items))
            zeros = [Math(f"(C q̇)_{i + 1}", r"(C\dot q)_{%d}" % (i + 1)) for i, v in enumerate(Cq) if v == 0]
            if zeros:
                d.add(Para(d.zero_note(zeros)))
        return
    small = d.fits(C, "C(q, q̇)")
    if small:
        Cp = C.applyfunc(lambda e: d.present(d.form(e)))
        d.add(Equation(LABELS["C"], Cp, key="C"))
    items = [(d.element("c", i + 1, j + 1, k + 1), v) for (i, j, k), v in c.items()]
    if not items:
        if not small:
            d.add(Equation(LABELS["C"], sp.zeros(n, n), key="C"))
        return
    intro = ["The nonzero Christoffel symbols (symmetric in j, k), ", definition, ", with ", sum_def, ":"]
    if small:
        d.add(Para(intro), Bullets([[Math(m.text + " = ", m.latex + " = "), v] for m, v in items]))
        return
    d.add(Para(["The Christoffel symbols of M (symmetric in j, k):"]), *displays,
          Para(["the nonzero ones:"]), Elements([Equation(m, v, key=f"christoffel[{m.text}]") for m, v in items]))
    Cs = sp.Matrix(n, n, lambda i, j: sp.Add(*[_c_symbol(d, i, min(j, k), max(j, k)) * qd[k]
                                               for k in range(n) if cijk(i, j, k) != 0]))
    elements = [Equation(d.element("C", i + 1, j + 1), Cs[i, j]) for i in range(n) for j in range(n) if Cs[i, j] != 0]
    zeros = [d.element("C", i + 1, j + 1) for i in range(n) for j in range(n) if Cs[i, j] == 0]
    d.add(Para(["and the elements of ", LABELS["C"], " in them:"]), Elements(elements))
    if zeros:
        d.add(Para(d.zero_note(zeros)))


# ----------------------------------------------------------------------------- g
def build_g(d):
    _heading(d)
    d.matrix("g", LABELS["g"], _g(d), name="g")
    _fallback(d, "g")


def _fallback(d, key):
    if any(k == key for k, _ in d.incomplete):
        d.add(Para([f"Elements of {key} over the size budget are printed as computed (unsimplified); "
                    "they follow from the definitions"]), *dynamics_definitions(), d.export_note(LABELS[key]))


# ----------------------------------------------------------------------------- friction
def moving(expr):
    """``expr`` with ``|sgn(q̇)|`` written as 1, its value for ``q̇ ≠ 0`` (an asymmetric Coulomb
    friction, Corke's Puma: ``½ (F_c+ + F_c−) sgn(q̇) + ½ (F_c+ − F_c−) |sgn(q̇)|``)."""
    return expr.replace(lambda e: isinstance(e, sp.Abs) and isinstance(e.args[0], sp.sign), lambda e: sp.Integer(1))


def _friction_parts(d):
    """``(τ_f written for moving joints, whether it had |sgn(q̇)|)``."""
    def run():
        raw = clean(sp.Matrix(d.robot.friction_torque(numeric=d.o.numeric)))
        return moving(raw), raw.has(sp.Abs)
    return d.memo("friction", run)


def _friction(d):
    return _friction_parts(d)[0]


def build_friction(d):
    fr = _friction(d)
    if any(x != 0 for x in fr):
        _heading(d)
        d.add(Equation(Math("τ_f(q̇)", r"\tau_f(\dot q)"), fr, key="friction"))
        if _friction_parts(d)[1]:
            d.add(Para(["The Coulomb friction differs by direction (", Math("F_c+ ≠ F_c−", r"F_{c+} \neq F_{c-}"),
                        "): written for moving joints, ", Math("q̇_k ≠ 0", r"\dot q_k \neq 0"), " (where ",
                        Math("|sgn(q̇_k)| = 1", r"|\operatorname{sgn}(\dot q_k)| = 1"),
                        "); at rest a joint's Coulomb term is 0."]))


# ----------------------------------------------------------------------------- the equations of motion
def build_eom(d):
    _heading(d)
    r, n = d.robot, d.robot.n
    M, g, fr = _M(d), _g(d), _friction(d)
    C = coriolis(d)
    qd, qdd = list(r.qd), list(r.qdd)
    d.add(Heading("Equations of motion", 3))
    limit = 4 * 80 * n                     # operations of all rows written out: a small arm's
    if C is not None and sum(sp.count_ops(x) for x in list(M) + list(g)) <= limit:
        # the rows' operations, M, g and the friction first: a row's C q̇ is only simplified while the
        # sum is within the limit (past it the rows are not written out)
        total = sum(sp.count_ops(t) for i in range(n) for t in [M[i, j] for j in range(n)] + [g[i], fr[i]])
        rows = []
        for i in range(n):
            if total > limit:
                break
            Cq = tidy(d.form(sp.Add(*[C[i, j] * qd[j] for j in range(n)])).value, qd)
            total += sp.count_ops(Cq)
            rows.append([(M[i, j], qdd[j]) for j in range(n)] + [(Cq, None), (g[i], None), (fr[i], None)])
        if total <= limit:
            d.add(*[Equation(Math(f"τ_{i + 1}", f"\\tau_{{{i + 1}}}"), Terms(row), key=f"tau[{i + 1}]")
                    for i, row in enumerate(rows)])
            return
    # big arms: in terms of the elements printed above
    d.add(Para(["In terms of the elements of M, C and g (", Math("M_ji = M_ij", "M_{ji} = M_{ij}"),
                "" if C is not None else "; h = C(q, q̇) q̇", "):"]))
    items = []
    for i in range(n):
        terms = [(_named("M", min(i, j), max(i, j)), qdd[j]) for j in range(n) if M[i, j] != 0]
        if C is not None:
            terms += [(_named("C", i, j), qd[j]) for j in range(n) if C[i, j] != 0]
        else:
            terms.append((sp.Symbol(f"h_{i + 1}"), None))
        if g[i] != 0:
            terms.append((_named("g", i), None))
        terms.append((fr[i], None))
        items.append(Equation(Math(f"τ_{i + 1}", f"\\tau_{{{i + 1}}}"), Terms(terms)))
    d.add(Elements(items))


def _named(name, *idx):
    return sp.Symbol(f"{name}_{''.join(str(i + 1) for i in idx)}", real=True)


def dynamics_definitions():
    return [
        Equation(Math("M(q)", "M(q)"),
                 Math("Σ_i [ m_i J_v,iᵀ J_v,i + J_ω,iᵀ R_i I_i R_iᵀ J_ω,i ] + diag(r_i² J_m,i)",
                      r"\sum_i \left[ m_i J_{v,i}^T J_{v,i} + J_{\omega,i}^T R_i I_i R_i^T J_{\omega,i} \right]"
                      r" + \mathrm{diag}(r_i^2 J_{m,i})")),
        Equation(Math("g_k(q)", "g_k(q)"),
                 Math("∂P/∂q_k,  P = −Σ_i m_i g_0ᵀ r_c,i(q)",
                      r"\frac{\partial P}{\partial q_k},\quad P = -\sum_i m_i\, g_0^T r_{c,i}(q)")),
        Para(["with ", Math("J_v,i", r"J_{v,i}"), ", ", Math("J_ω,i", r"J_{\omega,i}"),
              " the Jacobians of the centre of mass of link i, ", Math("R_i", "R_i"), " its orientation and ",
              Math("r_c,i", r"r_{c,i}"), " its centre of mass in the base frame, ", Math("I_i", "I_i"),
              " its inertia about the centre of mass in link axes, and ", Math("g_0", "g_0"),
              " the gravity vector."]),
    ]


sections.register(sections.Section("inertia", "the link inertials", build_inertia, "dynamics"))
sections.register(sections.Section("M", "M(q)", build_M, "dynamics"))
sections.register(sections.Section("C", "C(q, q̇)", build_C, "dynamics", aliases=("christoffel",)))
sections.register(sections.Section("g", "g(q)", build_g, "dynamics"))
sections.register(sections.Section("friction", "the friction", build_friction, "dynamics"))
sections.register(sections.Section("eom", "the equations of motion", build_eom, "dynamics", aliases=("tau",)))
