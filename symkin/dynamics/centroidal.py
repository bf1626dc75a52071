"""Centroidal quantities and configuration-space functions (CasADi builders):

* ``com(q)`` -- the centre of mass in the world frame (3-vector);
* ``jacobian_com(q)`` -- its Jacobian, ``3 x nv`` (``c_dot = J_com v``);
* ``Ag(q)`` -- the centroidal momentum matrix, ``6 x nv``: ``h_G = Ag v = [l; k_G]``, the linear
  momentum and the angular momentum about the centre of mass, in world axes (Pinocchio's ``ccrba``);
* ``dAg_v(q, v)`` -- its bias ``Ag_dot v`` (``h_G_dot = Ag a + Ag_dot v``; Pinocchio's
  ``computeCentroidalMomentumTimeVariation`` at ``a = 0``);
* ``integrate(q, v)`` and ``difference(q0, q1)`` -- the Lie-group operations of :mod:`symkin.joints`.

Written once over the chain's bodies (a multi-DoF joint's massless leading bodies add nothing): each
body's COM ``c_i`` and inertia ``I_i`` in world axes from its link frame, its COM velocity rows
``J_ci = Jv_i - [c_i] Jw_i`` from its spatial Jacobian, then ``Ag = sum_i [m_i J_ci; I_i Jw_i +
m_i [c_i - c] J_ci]``. The time derivative is taken along ``v`` (:meth:`Chain.along`).
"""
from __future__ import annotations

import casadi as ca

from .. import floating, lie
from ..kinematics.jacobians import link_jacobians
from ..kinematics.sx import make
from ..quantities import builder


def _bodies(chain, q):
    """``[(m, c_world, I_world about c, J_s)]`` of the bodies with mass."""
    E = chain.E
    out = []
    for i, (T, Js) in enumerate(link_jacobians(chain, q)):
        lk = chain.links[i]
        if E.is_zero(lk.mass):
            continue
        R, p = T[0:3, 0:3], T[0:3, 3:4]
        out.append((lk.mass, p + R @ lk.com, R @ lk.inertia @ R.T, Js))
    return out


def centre_of_mass(chain, q):
    """``(c, m_total, bodies)``."""
    bodies = _bodies(chain, q)
    mtot = sum((b[0] for b in bodies), 0)
    c = sum((b[0] * b[1] for b in bodies), chain.E.zeros(3, 1)) / mtot
    return c, mtot, bodies


def com_jacobian(chain, q):
    E = chain.E
    c, mtot, bodies = centre_of_mass(chain, q)
    J = E.zeros(3, chain.n)
    for m, ci, _, Js in bodies:
        J = J + m * (Js[0:3, :] - lie.hat(ci, E) @ Js[3:6, :])
    return J / mtot


def centroidal_matrix(chain, q):
    E = chain.E
    c, _, bodies = centre_of_mass(chain, q)
    A_lin, A_ang = E.zeros(3, chain.n), E.zeros(3, chain.n)
    for m, ci, Ii, Js in bodies:
        Jw = Js[3:6, :]
        Jc = Js[0:3, :] - lie.hat(ci, E) @ Jw
        A_lin = A_lin + m * Jc
        A_ang = A_ang + Ii @ Jw + m * (lie.hat(ci - c, E) @ Jc)
    return E.vstack([A_lin, A_ang])


def _need_mass(robot, what):
    if all(j.link.mass == 0 for j in robot.joints):
        raise ValueError(f"{robot.name} has no mass: {what} is not defined")


@builder("com", inputs=("q",), kind="vector", summary="c(q): the centre of mass in the world frame")
def _build_com(robot, chain, s):
    _need_mass(robot, "the centre of mass")
    return make("com", robot, s, ("q",), centre_of_mass(chain, s.q)[0], "com")


@builder("jacobian_com", inputs=("q",), kind="matrix",
         summary="J_com(q): the 3 x n Jacobian of the centre of mass (c_dot = J_com qd)")
def _build_jacobian_com(robot, chain, s):
    _need_mass(robot, "the centre of mass")
    return make("jacobian_com", robot, s, ("q",), com_jacobian(chain, s.q), "J_com")


@builder("Ag", inputs=("q",), kind="matrix",
         summary="A_G(q): the 6 x n centroidal momentum matrix, h_G = A_G qd = [l; k_G] in world axes")
def _build_Ag(robot, chain, s):
    _need_mass(robot, "the centroidal momentum")
    return make("Ag", robot, s, ("q",), ca.cse(centroidal_matrix(chain, s.q)), "Ag")


@builder("dAg_v", inputs=("q", "qd"), kind="vector",
         summary="A_G_dot(q, qd) qd: the bias of the centroidal momentum rate (h_G_dot = A_G qdd + this)")
def _build_dAg_v(robot, chain, s):
    _need_mass(robot, "the centroidal momentum")
    h = centroidal_matrix(chain, s.q) @ s.qd          # qd held fixed: d/dt at zero acceleration
    return make("dAg_v", robot, s, ("q", "qd"), ca.cse(chain.along(h, s.q, s.qd)), "dAg_v")


@builder("integrate", inputs=("q", "qd"), kind="vector",
         summary="q (+) v: the configuration reached from q with velocity v in unit time (Lie-group integration)")
def _build_integrate(robot, chain, s):
    from ..engines import CASADI
    out = floating.integrate(robot, _Slicer(s.q), _Slicer(s.qd), CASADI)
    return make("integrate", robot, s, ("q", "qd"), ca.vertcat(*out), "q_next")


@builder("difference", inputs=("q", "q1"), kind="vector", evaluable=False,
         summary="q1 (-) q: the velocity v with integrate(q, v) = q1 (Lie-group difference)")
def _build_difference(robot, chain, s):
    from ..engines import CASADI
    out = floating.difference(robot, _Slicer(s.q), _Slicer(s.q1), CASADI)
    return make("difference", robot, s, ("q", "q1"), ca.vertcat(*out), "v")


class _Slicer:
    """An SX column indexed by slices as a list (``x[a:b]`` -> list of entries)."""

    def __init__(self, x):
        self.x = x

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self.x[i] for i in range(*k.indices(self.x.size1()))]
        return self.x[k]
