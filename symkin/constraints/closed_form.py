"""Closed forms where the geometry of a closed mechanism gives them.

* The four-bar (Freudenstein 1955): with the ground pivots O2 = (0, 0), O4 = (d, 0), crank ``a`` at
  ``theta2``, coupler ``b``, rocker ``c`` at ``theta4`` (the direction from O4 to the coupler pin)::

      K1 cos(theta4) - K2 cos(theta2) + K3 = cos(theta2 - theta4),
      K1 = d/a,  K2 = d/c,  K3 = (a^2 - b^2 + c^2 + d^2) / (2 a c),

  solved by the tangent half-angle: ``A = cos t2 - K1 - K2 cos t2 + K3``, ``B = -2 sin t2``,
  ``C = K1 - (K2 + 1) cos t2 + K3``, ``theta4 = 2 atan2(-B -+ sqrt(B^2 - 4AC), 2A)`` (the open and the
  crossed branch).
* The Delta robot (docs/tutorials/delta.md): its inverse kinematics as three decoupled planar problems
  ``E_i cos(theta_i) + F_i sin(theta_i) + G_i = 0``, its forward kinematics as the intersection of
  three spheres.
"""
from __future__ import annotations

import math

import numpy as np


def freudenstein_constants(a, b, c, d):
    return d / a, d / c, (a * a - b * b + c * c + d * d) / (2 * a * c)


def freudenstein_residual(a, b, c, d, theta2, theta4):
    """``K1 cos(theta4) - K2 cos(theta2) + K3 - cos(theta2 - theta4)``."""
    K1, K2, K3 = freudenstein_constants(a, b, c, d)
    return K1 * math.cos(theta4) - K2 * math.cos(theta2) + K3 - math.cos(theta2 - theta4)


def fourbar_angles(a, b, c, d, theta2):
    """``[(theta3, theta4), ...]``: the coupler and rocker angles of both branches (open first), or ``[]``
    where the linkage cannot close at this crank angle."""
    K1, K2, K3 = freudenstein_constants(a, b, c, d)
    A = math.cos(theta2) - K1 - K2 * math.cos(theta2) + K3
    B = -2 * math.sin(theta2)
    C = K1 - (K2 + 1) * math.cos(theta2) + K3
    disc = B * B - 4 * A * C
    if disc < 0:
        return []
    out = []
    for sign in (-1, 1):
        t4 = 2 * math.atan2(-B + sign * math.sqrt(disc), 2 * A)
        Bx, By = d + c * math.cos(t4), c * math.sin(t4)
        t3 = math.atan2(By - a * math.sin(theta2), Bx - a * math.cos(theta2))
        out.append((t3, t4))
    return out


def fourbar_joints(a, b, c, d, theta2):
    """The built-in ``fourbar``'s joint vectors ``[q1, q2, q3]`` (relative angles) of both branches."""
    out = []
    for t3, t4 in fourbar_angles(a, b, c, d, theta2):
        q2 = t3 - theta2
        q3 = (t4 + math.pi) - t3            # the rocker from the coupler pin towards O4
        out.append(np.array([theta2, _wrap(q2), _wrap(q3)]))
    return out


def _wrap(x):
    return math.atan2(math.sin(x), math.cos(x))


# ----------------------------------------------------------------------------------------------
# the Delta robot


def delta_geometry(r_base, r_platform, upper, lower):
    """Leg directions ``n_i`` (radial, at 0, 120, 240 degrees) and the constants of the Delta."""
    angles = [0.0, 2 * math.pi / 3, 4 * math.pi / 3]
    n = [np.array([math.cos(t), math.sin(t), 0.0]) for t in angles]
    return n, float(r_base), float(r_platform), float(upper), float(lower)


def delta_ik(r_base, r_platform, upper, lower, p, branch=-1):
    """The actuated angles ``theta_i`` that put the platform centre at ``p`` (knee out: ``branch=-1``),
    one planar problem per leg: ``E cos(theta) + F sin(theta) + G = 0`` with, in the leg's radial (rho),
    tangential (tau) and vertical axes, ``E = -2 L a_rho``, ``F = 2 L a_z``,
    ``G = a_rho^2 + a_tau^2 + a_z^2 + L^2 - l^2`` (``a``: the platform joint relative to the shoulder).
    ``None`` where a leg cannot reach."""
    n, rb, rp, L, l = delta_geometry(r_base, r_platform, upper, lower)
    p = np.asarray(p, dtype=float)
    out = []
    for ni in n:
        ui = np.cross([0.0, 0.0, 1.0], ni)
        a_rho, a_tau, a_z = p @ ni + rp - rb, p @ ui, p[2]
        E, F, G = -2 * L * a_rho, 2 * L * a_z, a_rho ** 2 + a_tau ** 2 + a_z ** 2 + L * L - l * l
        disc = E * E + F * F - G * G
        if disc < 0:
            return None
        t = (-F + branch * math.sqrt(disc)) / (G - E)
        out.append(2 * math.atan(t))
    return np.array(out)


def delta_elbows(r_base, r_platform, upper, lower, theta):
    """The elbow points ``E_i`` of the upper arms at the actuated angles ``theta``."""
    n, rb, rp, L, l = delta_geometry(r_base, r_platform, upper, lower)
    return [rb * ni + L * (math.cos(t) * ni - math.sin(t) * np.array([0.0, 0.0, 1.0])) for ni, t in zip(n, theta)]


def delta_fk(r_base, r_platform, upper, lower, theta, branch=-1):
    """The platform centre for the actuated angles ``theta``: the intersection of the three spheres of
    radius ``l`` about ``E_i - r_p n_i`` (below the base: ``branch=-1``); ``None`` when they do not meet."""
    n, rb, rp, L, l = delta_geometry(r_base, r_platform, upper, lower)
    c = [e - rp * ni for e, ni in zip(delta_elbows(r_base, r_platform, upper, lower, theta), n)]
    # |p - c_i|^2 = l^2: subtracting the first from the others gives two planes
    A = np.array([2 * (c[1] - c[0]), 2 * (c[2] - c[0])])
    b = np.array([c[1] @ c[1] - c[0] @ c[0], c[2] @ c[2] - c[0] @ c[0]])
    # the line p = p0 + s w on both planes
    w = np.cross(A[0], A[1])
    p0 = np.linalg.lstsq(A, b, rcond=None)[0]
    w = w / np.linalg.norm(w)
    d = p0 - c[0]
    bq, cq = 2 * (d @ w), d @ d - l * l
    disc = bq * bq - 4 * cq
    if disc < 0:
        return None
    sols = [p0 + s * w for s in ((-bq - math.sqrt(disc)) / 2, (-bq + math.sqrt(disc)) / 2)]
    sols.sort(key=lambda x: x[2])
    return sols[0] if branch == -1 else sols[1]
