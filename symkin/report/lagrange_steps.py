"""``symkin derive ROBOT --steps``: the Euler-Lagrange derivation as the course notes take it.

For each link ``i`` (Spong, Hutchinson & Vidyasagar, ch. 7): the Jacobians of its centre of mass
``J_v,ci`` and ``J_ω,i`` (base frame), its centre of mass ``r_ci``, its kinetic energy
``K_i = ½ m_i v_ciᵀ v_ci + ½ ω_iᵀ R_i I_i R_iᵀ ω_i`` and its potential energy ``P_i = −m_i g_0ᵀ r_ci``;
each geared motor's ``K_m,k = ½ r_k² J_m,k q̇_k²`` (the rotor turns at ``r_k q̇_k``); then
``K = Σ K_i + Σ K_m,k``, ``P = Σ P_i``, ``L = K − P`` and, for each joint ``k``,
``∂L/∂q̇_k``, ``d/dt ∂L/∂q̇_k``, ``∂L/∂q_k`` and ``τ_k = d/dt ∂L/∂q̇_k − ∂L/∂q_k (+ τ_f,k)``.

Every step is computed from the one before (the energies from the link Jacobians, the joint steps
by differentiating ``L``), not from ``M``: :func:`steps` returns them for checking (their sum is
``½ q̇ᵀ M q̇``, the assembled ``τ_k`` are ``tau``). Bounded as the rest of ``derive``: a link's
energy over the size budget is named, not printed, and when the energies are too long to
differentiate on a page (a 6-DoF arm) the joint steps are written in the elements of ``M`` and
``P`` (``∂L/∂q̇_k = Σ_j M_kj q̇_j``, ...) and the document says so.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..dynamics import lagrange as lag
from ..model import Memo
from ..printing.printers import latex, text
from . import sections
from .document import Elements, Equation, Heading, Math, Para, Terms

sections.add_group("steps", "the worked Euler-Lagrange derivation: each link's J_v, J_ω, K_i, P_i, then L and "
                            "each joint's ∂L/∂q̇_k, d/dt ∂L/∂q̇_k, ∂L/∂q_k and τ_k (not printed by default)")


@dataclass
class Steps:
    """The raw (unsimplified) Euler-Lagrange steps of a robot, SymPy (0-based lists).

    ``Jv[i]``, ``Jw[i]`` (3 x n), ``r_c[i]`` (3 x 1), ``K[i]``, ``P[i]`` per moving body; ``K_motor[k]`` per
    coordinate; ``L``; and per coordinate (computed on first use, from ``L``): :meth:`dL_dqd`,
    :meth:`ddt`, :meth:`dL_dq`, :meth:`tau`."""
    robot: object
    Jv: list
    Jw: list
    r_c: list
    K: list
    P: list
    K_motor: list
    friction: list
    L: sp.Expr = None
    _memo: Memo = field(default_factory=lambda: Memo(namespaces=None), repr=False, compare=False)

    def _get(self, key, fn):
        return self._memo.get(key, fn)

    def dL_dqd(self, k):
        return self._get(("p", k), lambda: sp.diff(self.L, self.robot.qd[k]))

    def ddt(self, k):
        """``d/dt ∂L/∂q̇_k`` by the chain rule: ``Σ_j ∂(·)/∂q_j q̇_j + ∂(·)/∂q̇_j q̈_j``."""
        r = self.robot

        def run():
            p = self.dL_dqd(k)
            return sp.Add(*[sp.diff(p, r.q[j]) * r.qd[j] + sp.diff(p, r.qd[j]) * r.qdd[j] for j in range(r.n)])
        return self._get(("ddt", k), run)

    def dL_dq(self, k):
        return self._get(("q", k), lambda: sp.diff(self.L, self.robot.q[k]))

    def tau(self, k, friction=True):
        out = self.ddt(k) - self.dL_dq(k)
        return out + self.friction[k] if friction else out


def steps(robot, numeric=False, energies=None) -> Steps:
    """The Euler-Lagrange steps of ``robot`` (:class:`Steps`); ``energies``: ``(K_i list, P_i list)``
    to differentiate instead of the raw ones (the printed, simplified forms). The raw ones are
    computed once per robot (``robot.memo``)."""
    if energies is None:
        return robot.memo.get(("dynamics", "lagrange steps", bool(numeric)), lambda: _steps(robot, numeric, None))
    return _steps(robot, numeric, energies)


def _steps(robot, numeric, energies) -> Steps:
    chain = robot.chain(numeric)
    t = lag.link_terms(chain, robot.q)
    links, motors = lag.link_energies(chain, robot.q, robot.qd, t)
    K = [k for k, _ in links]
    P = [p for _, p in links]
    fr = list(robot.friction_torque(numeric=numeric))
    s = Steps(robot, [sp.Matrix(x) for x in t.Jv], [sp.Matrix(x) for x in t.Jw], [sp.Matrix(x) for x in t.p_com],
              K, P, motors, fr)
    Ks, Ps = energies if energies is not None else (K, P)
    s.L = sp.Add(*Ks) + sp.Add(*motors) - sp.Add(*Ps)
    return s


# ----------------------------------------------------------------------------- printing
def _math(d, expr, fmt_text, fmt_latex):
    """``Math`` of a template around one printed expression (``∂L/∂{}``)."""
    return Math(fmt_text.format(text(expr, d.notation)), fmt_latex.format(latex(expr, d.notation)))


def _polynomial_terms(expr, monomials):
    """``Terms`` of ``expr`` grouped by the given rate monomials (``q̈_1``, ``q̇_1 q̇_2``, ...), then the rest."""
    expr = sp.expand(expr)
    items, rest = [], expr
    poly_vars = sorted({s for m in monomials for s in m.free_symbols}, key=str)
    if poly_vars:
        P = sp.Poly(expr, *poly_vars)
        for m in monomials:
            c = P.coeff_monomial(m)
            if c != 0:
                items.append((c, m))
                rest -= c * m
    rest = sp.expand(rest)
    return items, rest


def _half_terms(d, form):
    """A kinetic energy as ``½ (M_11 q̇_1² + 2 M_12 q̇_1 q̇_2 + ...)`` (:class:`Terms`)."""
    qd = list(d.robot.qd)
    n = len(qd)
    monos = [qd[a] * qd[b] for a in range(n) for b in range(a, n)]
    items, rest = _polynomial_terms(2 * form.value, monos)
    return Terms([(d.present(d.form(c)), m) for c, m in items] + [(rest, None)], half=True)


def _present(d, expr):
    f = d.form(expr)
    return d.present(f), f


def build_steps(d):
    r, n = d.robot, d.robot.n
    numeric = d.o.numeric
    raw = d.memo("steps raw", lambda: steps(r, numeric))
    d.heading("Worked solution: the equations of motion by Euler-Lagrange")
    d.add(Para(["For each link i: the Jacobians ", Math("J_v,ci", r"J_{v,c_i}"), " and ", Math("J_ω,i", r"J_{\omega,i}"),
                " of its centre of mass ", Math("r_ci", r"r_{c_i}"), " (base frame), so that ",
                Math("v_ci = J_v,ci q̇", r"v_{c_i} = J_{v,c_i}\,\dot q"), " and ",
                Math("ω_i = J_ω,i q̇", r"\omega_i = J_{\omega,i}\,\dot q"), "; its kinetic energy ",
                Math("K_i = ½ m_i v_ciᵀ v_ci + ½ ω_iᵀ R_i I_i R_iᵀ ω_i",
                     r"K_i = \tfrac{1}{2} m_i\, v_{c_i}^T v_{c_i} + \tfrac{1}{2}\, \omega_i^T R_i I_i R_i^T \omega_i"),
                " (", Math("I_i", "I_i"), " about the centre of mass in link axes, ", Math("R_i", "R_i"),
                " the link's orientation) and its potential energy ",
                Math("P_i = −m_i g_0ᵀ r_ci", r"P_i = -m_i\, g_0^T r_{c_i}"), " (", Math("g_0", "g_0"),
                " the gravity vector)."]))
    skipped = []
    printed_K, printed_P = [], []
    forms_ok = True
    for i in range(len(raw.K)):
        link = r.joints[i].link
        k = i + 1
        d.add(Heading(f"Link {k}", 3))
        if link.mass == 0 and all(x == 0 for x in link.inertia):
            d.add(Para([f"Link {k} has no mass: ", Math(f"K_{k} = P_{k} = 0", f"K_{{{k}}} = P_{{{k}}} = 0"), "."]))
            printed_K.append(sp.Integer(0))
            printed_P.append(sp.Integer(0))
            continue
        for key, name, M in ((f"Jv_c{k}", ("J_v,c%d" % k, r"J_{v,c_{%d}}" % k), raw.Jv[i]),
                             (f"Jw_{k}", ("J_ω,%d" % k, r"J_{\omega,%d}" % k), raw.Jw[i]),
                             (f"r_c{k}", ("r_c%d" % k, r"r_{c_{%d}}" % k), raw.r_c[i])):
            d.matrix(key, Math(*name), d.shown(key, lambda M=M: M))
        Kp, fK = _present(d, raw.K[i])
        Pp, fP = _present(d, raw.P[i])
        for sym, lat, value, f, key in ((f"K_{k}", f"K_{{{k}}}", _half_terms(d, fK) if fK.complete else Kp, fK,
                                         f"K[{k}]"),
                                        (f"P_{k}", f"P_{{{k}}}", Pp, fP, f"P[{k}]")):
            if f.complete:
                d.add(Elements([Equation(Math(sym, lat), value, key=key)]))
            else:
                forms_ok = False
                skipped.append(sym)
                d.add(Para([Math(sym, lat), f" is over the size budget of {d.o.budget} terms (raise it with "
                            "--budget); it follows from the definitions above."]))
        printed_K.append(Kp)
        printed_P.append(Pp)
    motors = [(k, m) for k, m in enumerate(raw.K_motor) if m != 0]
    if motors:
        d.add(Heading("Motors", 3))
        d.add(Para(["A motor of rotor inertia ", Math("J_m", "J_m"), " driving joint k through a gear of ratio ",
                    Math("r", "r"), " turns at ", Math("r q̇_k", r"r\,\dot q_k"), ": ",
                    Math("K_m,k = ½ J_m (r q̇_k)² = ½ r² J_m q̇_k²",
                         r"K_{m,k} = \tfrac{1}{2} J_m (r\,\dot q_k)^2 = \tfrac{1}{2} r^2 J_m\,\dot q_k^2"), "."]))
        d.add(Elements([Equation(Math(f"K_m,{k + 1}", f"K_{{m,{k + 1}}}"), _half_terms(d, d.form(m)),
                                 key=f"K_motor[{k + 1}]")
                        for k, m in motors]))
    # -- the Lagrangian
    d.add(Heading("The Lagrangian", 3))
    total_size = sum(d.form(x).size for x in printed_K + printed_P)
    limit = 4 * 80 * n
    small = forms_ok and total_size <= limit
    Ktot = sp.Add(*printed_K) + sp.Add(*[m for _, m in motors])
    Ptot = sp.Add(*printed_P)
    sumK = Math("Σ_i K_i" + (" + Σ_k K_m,k" if motors else ""), r"\sum_i K_i" + (r" + \sum_k K_{m,k}" if motors else ""))
    if small:
        d.add(Equation(Math("K", "K"), [sumK, _half_terms(d, d.form(Ktot))], key="K"))
        d.add(Equation(Math("P", "P"), [Math("Σ_i P_i", r"\sum_i P_i"), d.present(d.form(Ptot))], key="P"))
    else:
        d.add(Equation(Math("K", "K"), [sumK, Math("½ q̇ᵀ M(q) q̇", r"\tfrac{1}{2}\,\dot q^T M(q)\,\dot q")]),
              Equation(Math("P", "P"), Math("Σ_i P_i", r"\sum_i P_i")))
    d.add(Equation(Math("L", "L"), Math("K − P", "K - P")))
    # -- the joints
    d.add(Heading("The Euler-Lagrange equations", 3))
    d.add(Para(["For each joint k, ", Math("d/dt ∂L/∂q̇_k − ∂L/∂q_k = τ_k",
                                          r"\frac{d}{dt}\frac{\partial L}{\partial \dot q_k} - "
                                          r"\frac{\partial L}{\partial q_k} = \tau_k"),
                *([" (with the friction ", Math("τ_f,k", r"\tau_{f,k}"), " added)"]
                  if any(x != 0 for x in raw.friction) else []), ":"]))
    if small:
        fast = steps(r, numeric, energies=(printed_K, printed_P))
        fast.L = Ktot - Ptot
        d.memo("steps printed", lambda: fast)
        for k in range(n):
            _joint_expanded(d, fast, k)
    else:
        skipped.append("the joint steps written out")
        d.add(Para(["The energies are too long to differentiate on a page (their printed terms: ",
                    f"{total_size} operations, over {limit}" if forms_ok else "some over the size budget",
                    "), so the joint steps are written in the elements of ", Math("M(q)", "M(q)"),
                    " (", Math("K = ½ Σ_ij M_ij q̇_i q̇_j", r"K = \tfrac{1}{2}\sum_{ij} M_{ij}\,\dot q_i \dot q_j"),
                    ") and ", Math("P", "P"), "; the dynamics sections (--dynamics) print them:"]))
        d.add(Elements([
            Equation(Math("∂L/∂q̇_k", r"\frac{\partial L}{\partial \dot q_k}"), Math("Σ_j M_kj q̇_j", r"\sum_j M_{kj}\,\dot q_j")),
            Equation(Math("d/dt ∂L/∂q̇_k", r"\frac{d}{dt}\frac{\partial L}{\partial \dot q_k}"),
                     Math("Σ_j M_kj q̈_j + Σ_j Σ_l ∂M_kj/∂q_l q̇_l q̇_j",
                          r"\sum_j M_{kj}\,\ddot q_j + \sum_j \sum_l \frac{\partial M_{kj}}{\partial q_l}\,\dot q_l \dot q_j")),
            Equation(Math("∂L/∂q_k", r"\frac{\partial L}{\partial q_k}"),
                     Math("½ Σ_i Σ_j ∂M_ij/∂q_k q̇_i q̇_j − ∂P/∂q_k",
                          r"\tfrac{1}{2}\sum_i \sum_j \frac{\partial M_{ij}}{\partial q_k}\,\dot q_i \dot q_j - "
                          r"\frac{\partial P}{\partial q_k}")),
            Equation(Math("τ_k", r"\tau_k"), Math("Σ_j M_kj q̈_j + Σ_j C_kj q̇_j + g_k + τ_f,k",
                                                  r"\sum_j M_{kj}\,\ddot q_j + \sum_j C_{kj}\,\dot q_j + g_k + \tau_{f,k}"))]))
    d.doc.data["steps_skipped"] = skipped


def _joint_expanded(d, s, k):
    r = d.robot
    qd, qdd = list(r.qd), list(r.qdd)
    dk = r.qd[k]
    qk = r.q[k]
    K = k + 1
    d.add(Heading(f"Joint {K}", 4))
    p = d.form(s.dL_dqd(k)).value
    items, rest = _polynomial_terms(p, qd)
    e1 = Equation(_math(d, dk, "∂L/∂{}", r"\frac{{\partial L}}{{\partial {}}}"),
                  Terms([(d.present(d.form(c)), m) for c, m in items] + [(rest, None)]), key=f"dL_dqd[{K}]")
    dt = d.form(s.ddt(k)).value
    items, rest = _polynomial_terms(dt, qdd)
    e2 = Equation(_math(d, dk, "d/dt ∂L/∂{}", r"\frac{{d}}{{dt}}\frac{{\partial L}}{{\partial {}}}"),
                  Terms([(d.present(d.form(c)), m) for c, m in items] + [(d.present(d.form(rest)), None)]),
                  key=f"ddt_dL_dqd[{K}]")
    dq = d.form(s.dL_dq(k)).value
    vel = sp.expand(dq - dq.xreplace({x: 0 for x in qd}))
    grav = sp.expand(dq - vel)
    e3 = Equation(_math(d, qk, "∂L/∂{}", r"\frac{{\partial L}}{{\partial {}}}"),
                  Terms([(d.present(d.form(vel)), None), (d.present(d.form(grav)), None)]), key=f"dL_dq[{K}]")
    # τ_k: the q̈ terms, the velocity terms, gravity, friction
    dt_vel = sp.expand(rest)
    coriolis = d.present(d.form(dt_vel - vel))
    tau_items = [(d.present(d.form(c)), m) for c, m in items] + [(coriolis, None), (d.present(d.form(-grav)), None),
                                                              (s.friction[k], None)]
    e4 = Equation(Math(f"τ_{K}", f"\\tau_{{{K}}}"), Terms(tau_items), key=f"steps_tau[{K}]")
    d.add(Elements([e1, e2, e3, e4]))


sections.register(sections.Section("steps", "the Euler-Lagrange steps", build_steps, "steps", default=False))
