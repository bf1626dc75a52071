"""Spatial algebra on pairs of 3-vectors, for the recursive algorithms.

Conventions (the same as the rest of symkin and Pinocchio):

* spatial motion vectors ``[v; w]`` and forces ``[f; n]`` are linear first, stored as pairs
  ``(lin, ang)`` of 3-vectors (engine columns, 3 x 1);
* a transform is ``(R, p)`` with ``T = T_parent_child``;
* a spatial inertia is ``(m, h, Io)``: mass, first moment ``h = m c`` and the 3x3 rotational
  inertia about the frame origin, i.e. the 6x6 matrix ``[[m 1, -[h]], [[h], Io]]``; ten
  numbers, and closed under change of frame and under time differentiation.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..lie import hat


def symmetric(E, entry):
    """The symmetric 3x3 matrix with entries ``entry(r, c)``, computed for ``r <= c`` only."""
    rows = [[None] * 3 for _ in range(3)]
    for r in range(3):
        for c in range(r, 3):
            rows[r][c] = rows[c][r] = entry(r, c)
    return E.matrix(rows)


# ----------------------------------------------------------------------------
# spatial algebra; a transform is (R, p) with T = T_parent_child; every function takes the engine E


def motion_to_child(E, R, p, m):
    """Motion ``(v, w)`` in parent coordinates -> child coordinates."""
    v, w = m
    return E.mm(R.T, v - E.cross(p, w)), E.mm(R.T, w)


def force_to_parent(E, R, p, f):
    """Force ``(f, n)`` in child coordinates -> parent coordinates."""
    fp = E.mm(R, f[0])
    return fp, E.mm(R, f[1]) + E.cross(p, fp)


def cross_motion(E, a, m):
    """``a x m`` for motion vectors: ``(w x mv + v x mw, w x mw)``."""
    v, w = a
    return E.cross(w, m[0]) + E.cross(v, m[1]), E.cross(w, m[1])


def cross_force(E, a, f):
    """``a x* f`` for a motion ``a`` and a force ``f``: ``(w x f, w x n + v x f)``."""
    v, w = a
    return E.cross(w, f[0]), E.cross(w, f[1]) + E.cross(v, f[0])


def add6(a, b):
    return a[0] + b[0], a[1] + b[1]


def sub6(a, b):
    return a[0] - b[0], a[1] - b[1]


def scale6(s, a):
    return s * a[0], s * a[1]


def dot6(E, a, b):
    return E.dot(a[0], b[0]) + E.dot(a[1], b[1])


@dataclass
class Inertia:
    """Spatial inertia ``(m, h, Io)``; see the module docstring."""
    m: object
    h: object
    Io: object

    def times(self, E, u):
        """The force ``I u`` of a motion ``u = (v, w)``: ``(m v + w x h, Io w + h x v)``."""
        v, w = u
        return self.m * v + E.cross(w, self.h), E.mm(self.Io, w) + E.cross(self.h, v)

    def body_force(self, E, a, v):
        """``I a + v x* (I v)``, the Newton-Euler force of a body with velocity ``v``, acceleration ``a``.

        Written with ``b = a_lin + w x v_lin`` (the classical acceleration of the frame origin):
        ``(m b + alpha x h + w x (w x h), Io alpha + h x b + w x (Io w))`` -- fewer products than
        forming ``I v`` and ``v x* (I v)``.
        """
        vl, w = v
        al, alpha = a
        b = al + E.cross(w, vl)
        lin = self.m * b + E.cross(alpha, self.h) + E.cross(w, E.cross(w, self.h))
        ang = E.mm(self.Io, alpha) + E.cross(self.h, b) + E.cross(w, E.mm(self.Io, w))
        return lin, ang

    def __add__(self, other):
        return Inertia(self.m + other.m, self.h + other.h, self.Io + other.Io)

    def to_parent(self, E, R, p):
        """The same inertia in parent coordinates (``T_parent_child = (R, p)``).

        ``h' = R h + m p``, ``Io' = R Io R^T - ([p][Rh] + [Rh][p]) - m [p][p]``.
        """
        # [a][b] + [b][a] = a b^T + b a^T - 2 (a.b) 1 ;  m [p][p] = (m p) p^T - m (p.p) 1; each symmetric
        # pair of entries computed once; the products R[c, k] A[r, k] and p_c h_r in the order CasADi's common
        # subexpressions then share with other products of the same factors (M: solo12 1319 -> 1267)
        h = E.mm(R, self.h)
        A = E.mm(R, self.Io)
        mp = self.m * p
        d = 2 * E.dot(p, h) + E.dot(mp, p)

        mul = E.mul

        def entry(r, c):
            x = sum((mul(R[c, k], A[r, k]) for k in range(3)), 0) - mul(p[r, 0], h[c, 0]) - mul(p[c, 0], h[r, 0]) \
                - mul(mp[r, 0], p[c, 0])
            return x + d if r == c else x
        return Inertia(self.m, h + mp, symmetric(E, entry))

    def rate(self, E, u):
        """``d/dt I = u x* I - I (u x)`` of an inertia moving with velocity ``u`` (mass rate 0).

        ``h' = m v + w x h``, ``Io' = [w] Io - Io [w] - ([v][h] + [h][v])``.
        """
        v, w = u
        Io, mul = self.Io, E.mul
        # [w] Io, entry by entry as (w x Io[:, c])_r with the products Io[., .] w_k in the order of times' Io w
        WI = [[mul(Io[(r + 2) % 3, c], w[(r + 1) % 3, 0]) - mul(Io[(r + 1) % 3, c], w[(r + 2) % 3, 0]) for c in range(3)]
              for r in range(3)]
        h = self.h
        d = 2 * E.dot(h, v)
        # the products h_r v_c in the order of times' h x v (the same state's momentum): CasADi's common
        # subexpressions do not see v_c h_r as the same

        def entry(r, c):
            x = WI[r][c] + WI[c][r] - mul(h[c, 0], v[r, 0]) - mul(h[r, 0], v[c, 0])
            return x + d if r == c else x
        return Inertia(0, self.m * v + E.cross(w, h), symmetric(E, entry))

    def matrix(self, E):
        """The 6x6 matrix ``[[m 1, -[h]], [[h], Io]]``."""
        H = hat(self.h, E)
        return E.vstack([E.hstack([self.m * E.eye(3), -H]), E.hstack([H, self.Io])])


def motion_matrix(E, R, p):
    """6x6 ``X`` with ``v_child = X v_parent`` (so ``f_parent = X^T f_child``)."""
    Rt = R.T
    return E.vstack([E.hstack([Rt, -(Rt @ hat(p, E))]), E.hstack([E.zeros(3, 3), Rt])])


def col6(E, a):
    """A pair ``(lin, ang)`` as one 6x1 column."""
    return E.vstack([a[0], a[1]])
