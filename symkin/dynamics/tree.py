"""The robot's constants arranged for the recursive algorithms (:class:`Tree` of :class:`Body` s),
and the joint transforms and body velocities of one state (:class:`Kinematics`).

Body ``i`` hangs from body ``parent[i]`` (``-1``: the base) and lives in the *moving joint frame*
of joint ``i`` (the frame after ``pre_i`` and the joint motion ``exp([xi_i] q_i)``, before
``post_i``), where the joint's motion subspace is the constant twist ``S_i = xi_i``
(``[0,0,0,0,0,1]`` for a DH revolute joint). A serial chain is the tree with ``parent[i] = i - 1``.
Constants are cleaned of round-off (``cos(pi/2) = 6e-17`` becomes 0) so that CasADi's and SymPy's
automatic ``0 * x = 0`` drops every structural zero.

The algorithms run over bodies; the robot's coordinates ``q`` (``n`` of them) map to the bodies'
joint values through :meth:`Tree.body_values` (a mimic joint moves as ``mult * q_master + offset``)
and results map back through :meth:`Tree.project` / :meth:`Tree.project_matrix` (``G^T tau_b``,
``G^T M_b G``), so mimic joints cost nothing where there are none.
"""
from __future__ import annotations

from ..joints import placement

from dataclasses import dataclass

from ..engines import Engine
from ..lie import hat
from ..model import JointType
from .spatial import Inertia, add6, motion_to_child, scale6


@dataclass
class Body:
    kind: JointType
    parent: int       # index of the parent body, -1 for the base
    KR: object        # constant part of T_parent_joint: rotation (3x3) ...
    Kp: object        # ... and translation (3x1)
    v: object         # joint twist (v, w) in the joint frame
    w: object
    inertia: Inertia  # the link in the moving joint frame
    axis: int | None  # k when w = +-e_k (a coordinate axis), else None
    axis_sign: int
    v_zero: bool
    multi: tuple | None = None   # (JointType, member, nq) for a body of a multi-DoF joint (symkin.joints)

    @property
    def S(self):
        return self.v, self.w


@dataclass
class Tree:
    E: Engine
    bodies: list
    gravity: object   # 3x1, world coordinates
    chain: object     # the symkin.kinematics.Chain it was compiled from (coordinates, friction, motors)

    @property
    def nb(self) -> int:
        """The number of bodies."""
        return len(self.bodies)

    @property
    def n(self) -> int:
        """The number of coordinates."""
        return self.chain.n

    def body_values(self, q):
        return self.chain.body_values(q)

    def body_rates(self, qd):
        return None if qd is None else self.chain.body_rates(qd)

    def project(self, tau_b):
        """Body generalised forces -> coordinate forces ``G^T tau_b`` (a list)."""
        c = self.chain
        if not c.mimic:
            return list(tau_b)
        out = [0] * c.n
        for i, t in enumerate(tau_b):
            out[c.coord[i]] = out[c.coord[i]] + (t if c.plain(i) else c.mult[i] * t)
        return out

    def project_matrix(self, A):
        """A body matrix (nested lists) -> ``G^T A G`` over the coordinates."""
        c = self.chain
        if not c.mimic:
            return A
        n = c.n
        g = [1 if c.plain(i) else c.mult[i] for i in range(self.nb)]
        out = [[0] * n for _ in range(n)]
        for i in range(self.nb):
            for j in range(self.nb):
                if not self.E.is_zero(A[i][j]):
                    out[c.coord[i]][c.coord[j]] = out[c.coord[i]][c.coord[j]] + g[i] * g[j] * A[i][j]
        return out

    def ancestors(self, i: int):
        """``i``, its parent, ..., up to the body on the base (child first)."""
        while i >= 0:
            yield i
            i = self.bodies[i].parent


def compile_tree(chain) -> Tree:
    """The constants of a :class:`symkin.kinematics.Chain` arranged for the recursive algorithms.

    ``K_i = post_parent(i) pre_i`` (``post_-1 = base``) and the link inertials moved from the link
    frame into the moving joint frame, all in the chain's engine.
    """
    E = chain.E
    bodies = []
    for i in range(chain.nb):
        p = chain.parent[i]
        K = E.clean((chain.base if p < 0 else chain.post[p]) @ chain.pre[i])
        tw = E.clean(chain.twist[i])
        v, w = tw[0:3, 0:1], tw[3:6, 0:1]
        nums = [E.value(w[k, 0]) for k in range(3)]
        axis, sign = None, 1
        if all(x is not None for x in nums):
            nz = [k for k in range(3) if nums[k] != 0.0]
            if len(nz) == 1 and abs(nums[nz[0]]) == 1.0:
                axis, sign = nz[0], (1 if nums[nz[0]] > 0 else -1)
        v_zero = all(E.value(v[k, 0]) == 0.0 for k in range(3))
        # the link's inertial, from the link frame (after post) into the moving joint frame
        P = chain.post[i]
        Rp, pp = P[0:3, 0:3], P[0:3, 3:4]
        link = chain.links[i]
        mass = link.mass
        c = Rp @ link.com + pp
        Ic = Rp @ link.inertia @ Rp.T
        Io = Ic + mass * (E.dot(c, c) * E.eye(3) - c @ c.T)
        inertia = Inertia(mass, E.clean(mass * c), E.clean(Io))
        bodies.append(Body(chain.types[i], p, K[0:3, 0:3], K[0:3, 3:4], v, w, inertia, axis, sign, v_zero,
                           chain.multi[i]))
    return Tree(E, bodies, chain.gravity, chain)


def _rotation(E, b: Body, c, s):
    """``exp([w] q)``: Rodrigues ``c 1 + s [w] + (1 - c) w w^T``, exact for +-x, +-y, +-z axes."""
    if b.axis is not None:
        k = b.axis
        sg = s if b.axis_sign > 0 else -s
        R = [[0] * 3 for _ in range(3)]
        i, j = (k + 1) % 3, (k + 2) % 3
        R[k][k] = 1
        R[i][i], R[j][j] = c, c
        R[i][j], R[j][i] = -sg, sg
        return E.matrix(R)
    w = b.w
    return c * E.eye(3) + s * hat(w, E) + (1 - c) * (w @ w.T)


def joint_transform(E, b: Body, qi):
    """``(R, p)`` of ``T_parent_body = K exp([xi] q)`` (a multi-DoF joint: ``K`` times its placement)."""
    if b.multi is not None:
        if b.multi[1] > 0:
            return b.KR, b.Kp
        Rj, pj = placement(E, b.multi[0], qi)
        return b.KR @ Rj, b.KR @ pj + b.Kp
    if b.kind is JointType.PRISMATIC:
        return b.KR, b.KR @ (qi * b.v) + b.Kp
    Rj = _rotation(E, b, E.cos(qi), E.sin(qi))
    R = b.KR @ Rj
    if b.v_zero:
        return R, b.Kp
    # p = (1 - R)(w x v) + w (w.v) q
    wv = E.cross(b.w, b.v)
    pj = wv - Rj @ wv + (E.dot(b.w, b.v) * qi) * b.w
    return R, b.KR @ pj + b.Kp


class Kinematics:
    """Joint transforms, body joint values/rates and body velocities of one state (shared by the algorithms).

    ``q``/``qd`` are the robot's coordinates; ``qb``/``qdb`` the bodies' joint values and rates.
    """

    def __init__(self, tree: Tree, q, qd=None):
        E = tree.E
        self.tree = tree
        self.qb = tree.body_values(q)
        self.qdb = tree.body_rates(qd)
        self.X = [joint_transform(E, b, self.qb[i]) for i, b in enumerate(tree.bodies)]
        self.v = None
        if qd is not None:
            self.v = []
            for i, b in enumerate(tree.bodies):
                R, p = self.X[i]
                own = scale6(self.qdb[i], b.S)
                self.v.append(own if b.parent < 0 else add6(motion_to_child(E, R, p, self.v[b.parent]), own))
            # the bodies of a multi-DoF joint share its child frame: each gets the joint's whole velocity
            # (S_k is constant in that frame, so its rate is v x S_k, and sum_k v x S_k qd_k = v_parent x S qd)
            for i in range(tree.nb - 1, -1, -1):
                b = tree.bodies[i]
                if b.multi is not None and b.multi[1] > 0:
                    self.v[i - 1] = self.v[i]
