"""Euler-Lagrange dynamics, written once for the SymPy and CasADi engines.

* ``M(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i + diag(r_i^2 Jm_i)``, from the
  link COM Jacobians (:func:`symkin.kinematics.link_jacobians`), so ``K = qd^T M qd / 2``;
* ``P(q) = -sum_i m_i g^T p_ci`` in the world gravity field ``chain.gravity``, ``g = dP/dq``;
* ``C_ij = sum_k Gamma_ijk qd_k`` with the Christoffel symbols
  ``Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2`` (so ``Mdot - 2C`` is skew);
* ``tau = M qdd + C qd + g + friction(qd)``; ``qdd = solve(M, tau - C qd - g - friction)``.

This is the textbook truth the fast recursive functions (:mod:`symkin.dynamics.recursive`) are checked
against. With SymPy the derivatives of ``M`` are taken once per entry and cached, and no
expression is expanded or simplified here (simplification belongs to the caller/printer).
"""
from __future__ import annotations

from dataclasses import dataclass, field


from .. import kinematics as kin
from .. import lie
from ..model import Memo
from . import friction



@dataclass
class LinkTerms:
    """COM position, COM Jacobians and world inertia of every link at one symbolic state."""
    p_com: list
    Jv: list
    Jw: list
    I_world: list
    mass: list


def link_terms(chain, q) -> LinkTerms:
    E = chain.E
    p_com, Jv, Jw, I_world, mass = [], [], [], [], []
    for i, (T, J_s) in enumerate(kin.link_jacobians(chain, q)):
        link = chain.links[i]
        R = T[0:3, 0:3]
        pc = R @ link.com + T[0:3, 3:4]
        J_com = kin.change_point(E, J_s, pc)
        p_com.append(pc)
        Jv.append(J_com[0:3, :])
        Jw.append(J_com[3:6, :])
        I_world.append(R @ link.inertia @ R.T)
        mass.append(link.mass)
    return LinkTerms(p_com, Jv, Jw, I_world, mass)


def mass_matrix(chain, q, armature=True, terms: LinkTerms | None = None):
    """``M(q)``, n x n, including the reflected motor inertia ``r^2 Jm`` when ``armature``."""
    E = chain.E
    t = terms or link_terms(chain, q)
    M = E.zeros(chain.n, chain.n)
    for i in range(chain.nb):
        if not E.is_zero(t.mass[i]):
            M = M + t.mass[i] * (t.Jv[i].T @ t.Jv[i])
        M = M + t.Jw[i].T @ t.I_world[i] @ t.Jw[i]
    if armature:
        M = M + _diag(E, friction.reflected_inertia(chain))
    return M


def _diag(E, items):
    n = len(items)
    return E.matrix([[items[i] if i == j else 0 for j in range(n)] for i in range(n)])


def kinetic_energy(chain, q, qd, M=None):
    M = mass_matrix(chain, q) if M is None else M
    return ((qd.T @ M @ qd) / 2)[0, 0]


def potential_energy(chain, q, terms: LinkTerms | None = None):
    """``P(q) = -sum_i m_i g^T p_ci`` (gravity ``chain.gravity`` in world coordinates)."""
    t = terms or link_terms(chain, q)
    P = 0
    for i in range(chain.nb):
        P = P - t.mass[i] * (chain.gravity.T @ t.p_com[i])[0, 0]
    return P


def gravity_vector(chain, q, P=None):
    """``g(q) = dP/dq`` as an n x 1 column."""
    E = chain.E
    P = potential_energy(chain, q) if P is None else P
    return E.jacobian(E.column([P]), q).T


class MassDerivatives:
    """``dM_ij/dq_k``, each computed once (``M`` symmetric, so only ``i <= j``)."""

    def __init__(self, E, M, q, n=None):
        self.E, self.M, self.q = E, M, q
        self.n = M.shape[0] if n is None else n
        self._d = {}
        if M is not None:
            flat = E.column([M[i, j] for i in range(self.n) for j in range(i, self.n)])
            J = E.jacobian(flat, q)
            r = 0
            for i in range(self.n):
                for j in range(i, self.n):
                    for k in range(self.n):
                        self._d[(i, j, k)] = J[r, k]
                    r += 1

    def __call__(self, i, j, k):
        if i > j:
            i, j = j, i
        key = (i, j, k)
        if key not in self._d:
            self._d[key] = self.M[i, j].diff(self.q[k])
        return self._d[key]


def mass_derivatives_from_jacobians(chain, q, terms: LinkTerms) -> MassDerivatives:
    """``dM/dq_k`` without differentiating ``M`` (SymPy): from the derivatives of the link Jacobians.

    With ``M = sum_i m_i Jv_i^T Jv_i + Jw_i^T Iw_i Jw_i`` and ``dIw_i/dq_k = [a] Iw_i - Iw_i [a]``,
    ``a = Jw_i[:, k]`` (because ``dR_i/dq_k = [a] R_i``):
    ``dM/dq_k = Y_k + Y_k^T``, ``Y_k = sum_i m_i Jv_i^T dJv_i/dq_k + Jw_i^T (Iw_i dJw_i/dq_k + [a] Iw_i Jw_i)``.
    Only the small Jacobian entries are differentiated; the big entries of ``M`` never are.
    """
    E = chain.E
    n = chain.n
    out = MassDerivatives(E, None, q, n=n)
    for k in range(n):
        Y = E.zeros(n, n)
        for i in range(chain.nb):
            Jv, Jw, Iw = terms.Jv[i], terms.Jw[i], terms.I_world[i]
            m = terms.mass[i]
            if not E.is_zero(m):
                Y = Y + m * (Jv.T @ E.diff(Jv, q[k]))
            a = Jw[:, k]
            Y = Y + Jw.T @ (Iw @ E.diff(Jw, q[k]) + lie.hat(a, E) @ (Iw @ Jw))
        for i in range(n):
            for j in range(i, n):
                out._d[(i, j, k)] = Y[i, j] + Y[j, i]
    return out


def christoffel_symbols(E, M, q, dM: MassDerivatives | None = None):
    """``c[i][j][k] = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2`` (symmetric in j, k)."""
    dM = dM or MassDerivatives(E, M, q)
    n = dM.n
    half = E.half
    c = [[[None] * n for _ in range(n)] for _ in range(n)]
    for i in range(n):
        for j in range(n):
            for k in range(j, n):
                c[i][j][k] = c[i][k][j] = half * (dM(i, j, k) + dM(i, k, j) - dM(j, k, i))
    return c


def coriolis_from_christoffel(E, c, qd):
    n = len(c)
    return E.matrix([[sum((c[i][j][k] * qd[k] for k in range(n)), 0) for j in range(n)]
                     for i in range(n)])


def friction_torque(chain, qd):
    """The friction torques as an n x 1 column (:func:`symkin.dynamics.friction.friction_torque`)."""
    return chain.E.column(friction.friction_torque(chain, qd))


@dataclass
class Lagrangian:
    """Every Euler-Lagrange term of one chain at one symbolic state (computed on first use)."""
    chain: object
    q: object
    qd: object
    _memo: Memo = field(default_factory=lambda: Memo(namespaces=None), repr=False, compare=False)

    def _get(self, key, fn):
        return self._memo.get(key, fn)

    @property
    def terms(self):
        return self._get("terms", lambda: link_terms(self.chain, self.q))

    @property
    def M(self):
        return self._get("M", lambda: mass_matrix(self.chain, self.q, terms=self.terms))

    @property
    def P(self):
        return self._get("P", lambda: potential_energy(self.chain, self.q, self.terms))

    @property
    def K(self):
        return self._get("K", lambda: kinetic_energy(self.chain, self.q, self.qd, self.M))

    @property
    def g(self):
        return self._get("g", lambda: gravity_vector(self.chain, self.q, self.P))

    @property
    def christoffel(self):
        return self._get("c", lambda: christoffel_symbols(self.chain.E, self.M, self.q, self.mass_derivatives))

    @property
    def mass_derivatives(self):
        """``dM_ij/dq_k``: from the link Jacobians with SymPy, by CasADi's AD of ``M`` with SX."""
        def make():
            if not self.chain.E.prefers_ad:
                return mass_derivatives_from_jacobians(self.chain, self.q, self.terms)
            return MassDerivatives(self.chain.E, self.M, self.q)
        return self._get("dM", make)

    @property
    def C(self):
        return self._get("C", lambda: coriolis_from_christoffel(self.chain.E, self.christoffel, self.qd))

    def friction(self):
        return self._get("friction", lambda: friction_torque(self.chain, self.qd))

    def tau(self, qdd, friction=True):
        out = self.M @ qdd + self.C @ self.qd + self.g
        return out + self.friction() if friction else out

    def qdd(self, tau, friction=True):
        rhs = tau - self.C @ self.qd - self.g
        if friction:
            rhs = rhs - self.friction()
        return self.chain.E.solve(self.M, rhs)


def link_energies(chain, q, qd, terms: LinkTerms | None = None):
    """The course notes' energies, link by link: ``[(K_i, P_i)]`` with
    ``K_i = m_i v_ci^T v_ci / 2 + w_i^T (R_i I_i R_i^T) w_i / 2`` (``v_ci = Jv_i qd``, ``w_i = Jw_i qd``)
    and ``P_i = -m_i g^T p_ci``; then the motors' ``r_k^2 Jm_k qd_k^2 / 2`` (a list, one per coordinate).
    Their sum is ``K = qd^T M qd / 2`` and ``P`` of :func:`potential_energy` (SymPy or CasADi)."""
    E = chain.E
    t = terms or link_terms(chain, q)
    out = []
    for i in range(chain.nb):
        v = t.Jv[i] @ qd
        w = t.Jw[i] @ qd
        K = (t.mass[i] * (v.T @ v)[0, 0] + (w.T @ t.I_world[i] @ w)[0, 0]) * E.half
        P = -t.mass[i] * (chain.gravity.T @ t.p_com[i])[0, 0]
        out.append((K, P))
    motors = [a * qd[k] ** 2 * E.half for k, a in enumerate(friction.reflected_inertia(chain))]
    return out, motors


__all__ = ["Lagrangian", "link_energies", "mass_matrix", "potential_energy", "kinetic_energy", "gravity_vector",
           "christoffel_symbols", "friction_torque"]
