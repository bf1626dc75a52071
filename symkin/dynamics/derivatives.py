"""Analytical derivatives of the rigid-body dynamics, written once over :class:`symkin.dynamics.tree.Tree`:
the partial derivatives of inverse dynamics (RNEA), the inverse mass matrix, and the partial
derivatives of forward dynamics (ABA).

* :func:`rnea_derivatives` -- ``tau``, ``dtau/dq``, ``dtau/dqd`` and ``dtau/dqdd = M`` of the rigid
  bodies in one forward and one backward pass (Carpentier & Mansard 2018, "Analytical derivatives
  of rigid body dynamics algorithms", Algorithm 1; Pinocchio's ``computeRNEADerivatives``).
* :func:`minverse` -- ``M^-1`` without forming ``M`` (Carpentier 2018, "Analytical inverse of the
  joint space inertia matrix", the articulated-body recursion; Pinocchio's ``computeMinverse``),
  reflected motor inertia included.
* :func:`aba_derivatives` -- ``qdd``, ``dqdd/dq = -M^-1 dtau/dq``, ``dqdd/dqd = -M^-1 dtau/dqd``
  and ``dqdd/dtau = M^-1``, with ``dtau/d(q, qd)`` evaluated at the forward-dynamics ``qdd``
  (Carpentier & Mansard 2018, Section IV; Pinocchio's ``computeABADerivatives``).

The recursions run in one common frame (the paper's world frame; here by default the moving frame of
the first body, see :class:`World`): a change of ``q_j`` moves the subtree
of body ``j`` rigidly, so in that frame every body of that subtree sees the same
velocity and acceleration increments ``dV/dq_j = v_parent x S_j`` and ``dA/dq_j = a_parent x S_j
+ v_parent x dV/dq_j`` (``S_j``: the joint's motion subspace in world coordinates), and the rigid
part of the motion cancels in ``S_i^T f_i``; the backward pass sums composite inertias ``Y``,
their rates ``dY`` and momenta ``h`` (the ``B`` of the paper is ``m -> dY m + m x* h``).
Friction and motor inertia are added by the callers (:mod:`symkin.dynamics.derivative_builders`):
the viscous term contributes ``diag(fv)`` to ``dtau/dqd``; the Coulomb term's derivative is 0
away from ``qd = 0`` (its sign function is flat there and undefined at 0).

Each function returns nested lists over the robot's coordinates (mimic joints folded in by
:meth:`Tree.project_matrix`, ``G^T A G``); the inverse mass matrix needs a tree without mimic
joints (:func:`minverse` falls back to :func:`ldl_inverse`, ``M = L D L^T``, with mimic joints).
"""
from __future__ import annotations

from ..joints import dimensions
from .recursive import crba, ldl_factor
from .spatial import add6, cross_force, cross_motion, dot6, scale6, sub6
from .tree import Kinematics, Tree


def motion_to_parent(E, R, p, m):
    """Motion ``(v, w)`` in child coordinates -> parent coordinates (``T_parent_child = (R, p)``)."""
    w = R @ m[1]
    return R @ m[0] + E.cross(p, w), w


def _compose(A, B):
    """``A B`` of placements ``(R, p)``; ``None`` is the identity."""
    if A is None:
        return B
    if B is None:
        return A
    return A[0] @ B[0], A[0] @ B[1] + A[1]


def _inverse(T):
    R, p = T
    return R.T, -(R.T @ p)


def frame_placements(tree: Tree, kin: Kinematics, frame: int):
    """``T_frame_i`` of every body ``i`` (``None`` for ``frame`` itself) and ``T_frame_base``, walking the
    tree (and the base, ``-1``) outward from body ``frame`` with the joint transforms of ``kin``."""
    parent = [b.parent for b in tree.bodies]
    X = {frame: None}
    todo = [frame]
    while todo:
        i = todo.pop()
        neighbours = [c for c in range(tree.nb) if parent[c] == i]
        if i >= 0:
            neighbours.append(parent[i])
        for j in neighbours:
            if j in X:
                continue
            if j >= 0 and parent[j] == i:            # down the tree
                X[j] = _compose(X[i], kin.X[j])
            else:                                    # up to the parent (or the base)
                X[j] = _compose(X[i], _inverse(kin.X[i]))
            todo.append(j)
    return [X[i] for i in range(tree.nb)], X[-1]


class World:
    """What the derivative recursions share for one state: each body's placement ``(R, p)`` in one
    common frame, its joint's motion subspace ``S`` there, its spatial inertia ``Y`` there, gravity
    there, and the tree's subtrees (``subtree[i]``: ``i`` and its descendants, in order).

    The recursions' results are pairings of motions with forces and stay the same when every vector
    is expressed in another common frame, so the frame need not be the world's: it is the moving
    frame of body ``frame`` (default 0, the first body), whose own placement, motion subspace and
    inertia are then the model's constants and whose neighbours' placements are their sparse joint
    transforms (fewer operations than the world frame: 18 % fewer for the Panda's derivatives, 34 %
    for the UR5's). ``frame=-1`` takes the world frame."""

    def __init__(self, tree: Tree, kin: Kinematics, frame: int = 0):
        E = tree.E
        self.tree, self.kin = tree, kin
        self.frame = frame
        if self.frame < 0:
            placements, base = [], None
            for i, b in enumerate(tree.bodies):
                placements.append(_compose(None if b.parent < 0 else placements[b.parent], kin.X[i]))
        else:
            placements, base = frame_placements(tree, kin, self.frame)
        self.gravity = tree.gravity if base is None else base[0] @ tree.gravity
        self.S, self.Y = [], []
        for i, b in enumerate(tree.bodies):
            if placements[i] is None:
                self.S.append(b.S)
                self.Y.append(b.inertia)
            else:
                R, p = placements[i]
                self.S.append(motion_to_parent(E, R, p, b.S))
                self.Y.append(b.inertia.to_parent(E, R, p))
        self.subtree = subtree_lists(tree)


def world_state(tree: Tree, q, qd=None, kin: Kinematics | None = None, world: World | None = None) -> World:
    """``world``, or the :class:`World` of ``(q, qd)``."""
    if world is not None:
        return world
    if kin is None:
        kin = Kinematics(tree, q, qd)
    return World(tree, kin)


def joint_heads(tree: Tree) -> list:
    """The first body of each body's joint (itself for a 1-DoF joint; the bodies of a multi-DoF joint
    are consecutive, :mod:`symkin.kinematics.chain`)."""
    return [i if b.multi is None else i - b.multi[1] for i, b in enumerate(tree.bodies)]


def joint_width(tree: Tree, i: int) -> int:
    """The number of bodies (velocity coordinates) of the joint whose first body is ``i``."""
    return 1 if tree.bodies[i].multi is None else dimensions(tree.bodies[i].multi[0])[1]


def _sum6(E, ms):
    out = ms[0]
    for m in ms[1:]:
        out = add6(out, m)
    return out


def _zero6(E):
    z = E.zeros(3, 1)
    return z, z


class BodyVectors:
    """What the backward pass of :func:`rnea_derivatives` pairs, per body ``i`` (6-vectors ``(v, w)`` in the common
    frame of :class:`World`): ``S`` the joint's motion subspace, ``Fa = Y S`` (``Y`` the composite inertia),
    ``Ft = B^T S``, ``Fv = B S + Y dA/dqd``, ``Fq0 = B dV/dq + Y dA/dq``, ``Fq = Fq0 + S x* f`` (``f`` the
    subtree's force), ``dAdq``, ``dVdq`` (None on the bodies of the base) and ``dAdv``; ``tau`` the bodies'
    torques; ``subtree`` the :class:`World`'s. :func:`pair` forms the derivative matrices from them."""

    NAMES = ("S", "Fq", "Fq0", "Fv", "Fa", "Ft", "dAdq", "dVdq", "dAdv")

    def __init__(self, nb):
        for a in self.NAMES:
            setattr(self, a, [None] * nb)
        self.tau = [0] * nb
        self.subtree = None


class Motions:
    """The bodies' velocities in the common frame of :class:`World` and what depends on them alone, per body ``i``:
    ``v``, ``dS = d/dt S_i`` (``v_parent x S_i`` for a 1-DoF joint, 0 on the base), ``own`` (a multi-DoF joint's
    ``S qd``, on its first body), the momentum ``h = Y_i v_i`` and the inertia rate ``dY = d/dt Y_i``."""

    def __init__(self, tree: Tree, W: World, qdb):
        E = tree.E
        bodies, nb = tree.bodies, tree.nb
        self.head = head = joint_heads(tree)
        self.v, self.dS, self.own = [None] * nb, [None] * nb, [None] * nb
        v = self.v
        for i, b in enumerate(bodies):
            S = W.S[i]
            par = bodies[head[i]].parent                     # the parent of the body's joint
            vp = v[par] if par >= 0 else None
            if b.multi is None:
                # d/dt S_i = v_i x S_i = v_parent x S_i (S_i x S_i = 0), which is also dV/dq_i, and 0 on the base:
                # an identity the SX graph does not find by itself
                own = scale6(qdb[i], S)
                v[i] = own if vp is None else add6(vp, own)
                self.dS[i] = _zero6(E) if vp is None else cross_motion(E, vp, S)
            elif head[i] == i:                               # a multi-DoF joint: its bodies share v
                cols = range(i, i + joint_width(tree, i))
                own = self.own[i] = _sum6(E, [scale6(qdb[k], W.S[k]) for k in cols])
                v_j = own if vp is None else add6(vp, own)
                for k in cols:
                    v[k] = v_j
        for i, b in enumerate(bodies):
            if b.multi is not None:
                self.dS[i] = cross_motion(E, v[i], W.S[i])   # d/dt S
        self.h = [W.Y[i].times(E, v[i]) for i in range(nb)]
        self.dY = [W.Y[i].rate(E, v[i]) for i in range(nb)]


class Bias:
    """Inverse dynamics at ``qdd = 0`` (``C qd + g``) in the common frame of :class:`World`, from the same
    :class:`Motions` as the derivative passes: per body the acceleration ``a0`` and the body's force ``f0``, and
    the joint torques ``tau`` (a list over the bodies). :func:`rnea_passes` at a ``qdd`` then needs only the
    part linear in it (``a = a0 + sum S qdd`` along the path, ``f = f0 + Y_i (a - a0)``), which is how the
    forward-dynamics derivatives share the bias of their ``qdd = M^-1 (tau - bias)`` with their passes."""

    def __init__(self, tree: Tree, W: World, mo: Motions, qdb, gravity=True):
        E = tree.E
        bodies, nb = tree.bodies, tree.nb
        self.motions = mo
        self.a0 = _accelerations(tree, W, mo, qdb, None, gravity)
        self.f0 = _forces(E, W, mo, self.a0)
        f = list(self.f0)
        self.tau = [0] * nb
        for i in range(nb - 1, -1, -1):
            self.tau[i] = dot6(E, W.S[i], f[i])
            if bodies[i].parent >= 0:
                f[bodies[i].parent] = add6(f[bodies[i].parent], f[i])


def _accelerations(tree: Tree, W: World, mo: Motions, qdb, qddb, gravity=True):
    """The bodies' accelerations in the common frame (``qddb`` None: at ``qdd = 0``)."""
    E = tree.E
    bodies = tree.bodies
    zero = E.zeros(3, 1)
    a_base = ((-W.gravity if gravity else zero), zero)
    head, v = mo.head, mo.v
    a = [None] * tree.nb
    for i, b in enumerate(bodies):
        S = W.S[i]
        par = bodies[head[i]].parent
        ap = a[par] if par >= 0 else a_base
        if b.multi is None:
            a[i] = ap if qddb is None else add6(ap, scale6(qddb[i], S))
            if par >= 0:
                a[i] = add6(a[i], scale6(qdb[i], mo.dS[i]))
        elif head[i] == i:
            cols = range(i, i + joint_width(tree, i))
            acc = ap if qddb is None else add6(ap, _sum6(E, [scale6(qddb[k], W.S[k]) for k in cols]))
            # v_j x (S qd) = v_parent x (S qd), since (S qd) x (S qd) = 0; nothing on the base
            a_j = acc if par < 0 else add6(acc, cross_motion(E, v[par], mo.own[i]))
            for k in cols:
                a[k] = a_j
    return a


def _forces(E, W: World, mo: Motions, a):
    """The bodies' Newton-Euler forces ``Y_i a_i + v_i x* h_i`` in the common frame, at the accelerations ``a``."""
    return [add6(W.Y[i].times(E, a[i]), cross_force(E, mo.v[i], mo.h[i])) for i in range(len(a))]


def _path_sums(tree: Tree, W: World, qddb):
    """``sum_j S_j qdd_j`` over the path of every body (its joint's bodies all included): the part of the
    bodies' accelerations linear in ``qdd``."""
    E = tree.E
    bodies = tree.bodies
    head = joint_heads(tree)
    out = [None] * tree.nb
    for i, b in enumerate(bodies):
        if head[i] != i:
            out[i] = out[head[i]]
            continue
        par = b.parent
        own = _sum6(E, [scale6(qddb[k], W.S[k]) for k in range(i, i + joint_width(tree, i))])
        out[i] = own if par < 0 else add6(out[par], own)
    return out


def rnea_passes(tree: Tree, q, qd, qdd, gravity=True, kin=None, world=None, bias: Bias | None = None) -> BodyVectors:
    """The forward and backward passes of :func:`rnea_derivatives`, up to the pairing: its :class:`BodyVectors`.
    ``bias``: the :class:`Bias` of the same state (and ``world``), whose accelerations and forces at ``qdd = 0``
    the passes then complete with the part linear in ``qdd``."""
    E = tree.E
    W = world_state(tree, q, qd, kin, world)
    bodies, nb = tree.bodies, tree.nb
    qdb, qddb = tree.body_rates(qd), tree.body_rates(qdd)
    mo = Motions(tree, W, qdb) if bias is None else bias.motions
    v, head = mo.v, mo.head
    if bias is None:
        a = _accelerations(tree, W, mo, qdb, qddb, gravity)
        f = _forces(E, W, mo, a)
    else:
        alpha = _path_sums(tree, W, qddb)
        a = [add6(bias.a0[i], alpha[i]) for i in range(nb)]
        f = [add6(bias.f0[i], W.Y[i].times(E, alpha[i])) for i in range(nb)]
    zero = E.zeros(3, 1)
    a_base = ((-W.gravity if gravity else zero), zero)
    out = BodyVectors(nb)
    out.subtree = W.subtree
    dVdq, dAdq, dAdv = out.dVdq, out.dAdq, out.dAdv
    for i, b in enumerate(bodies):
        S = W.S[i]
        par = bodies[head[i]].parent
        vp = v[par] if par >= 0 else None
        ap = a[par] if par >= 0 else a_base
        dS = mo.dS[i]
        dAdq[i] = cross_motion(E, ap, S)
        if vp is None:                                       # the body on the base: v_parent = 0
            dAdv[i] = dS
        else:
            dVdq[i] = dS if b.multi is None else cross_motion(E, vp, S)
            dAdq[i] = add6(dAdq[i], cross_motion(E, vp, dVdq[i]))
            dAdv[i] = add6(dS, dVdq[i])
    Y, dY, h = list(W.Y), list(mo.dY), list(mo.h)
    for i in range(nb - 1, -1, -1):
        S = out.S[i] = W.S[i]
        out.tau[i] = dot6(E, S, f[i])
        out.Fa[i] = Y[i].times(E, S)                          # Y S (the columns of M)
        dYS = dY[i].times(E, S)
        Sxh = cross_force(E, S, h[i])
        out.Ft[i] = sub6(dYS, Sxh)                            # B^T S
        out.Fv[i] = add6(add6(dYS, Sxh), Y[i].times(E, dAdv[i]))  # B S + Y dA/dqd
        Fq = Y[i].times(E, dAdq[i])                           # B dV/dq + Y dA/dq
        if dVdq[i] is not None:
            Fq = add6(Fq, add6(dY[i].times(E, dVdq[i]), cross_force(E, dVdq[i], h[i])))
        out.Fq0[i] = Fq
        out.Fq[i] = add6(Fq, cross_force(E, S, f[i]))         # + S x* f: the subtree turning with q_i
        par = bodies[i].parent
        if par >= 0:
            Y[par] = Y[par] + Y[i]
            dY[par] = dY[par] + dY[i]
            h[par] = add6(h[par], h[i])
            f[par] = add6(f[par], f[i])
    return out


def pair(tree: Tree, P: BodyVectors, mass_matrix=True, rows=None):
    """``(dtau_dq, dtau_dqd, M)`` over the bodies (nested lists; ``M`` None when ``mass_matrix=False``) from the
    :class:`BodyVectors` ``P``: for every body ``i`` and ``k`` in its subtree, ``Dq[i][k] = S_i . Fq_k``
    (``Fq0_k`` within one multi-DoF joint: there ``S_i`` turns with ``q_k`` too, which cancels the ``S_k x* f``
    term), ``Dv[i][k] = S_i . Fv_k``, ``M[i][k] = M[k][i] = S_i . Fa_k`` and, for ``k != i``,
    ``Dq[k][i] = Fa_k . dAdq_i + Ft_k . dVdq_i``, ``Dv[k][i] = Fa_k . dAdv_i + Ft_k . S_i``; the other entries 0.
    ``rows``: the terms of these bodies ``i`` only (bench/bench_rnea_pairing.py pairs the others in C)."""
    E, nb = tree.E, tree.nb
    head = joint_heads(tree)
    Dq = [[0] * nb for _ in range(nb)]
    Dv = [[0] * nb for _ in range(nb)]
    M = [[0] * nb for _ in range(nb)] if mass_matrix else None
    for i in (range(nb) if rows is None else rows):
        S = P.S[i]
        for k in P.subtree[i]:
            Dq[i][k] = dot6(E, S, P.Fq0[k] if head[k] == head[i] else P.Fq[k])
            Dv[i][k] = dot6(E, S, P.Fv[k])
            if M is not None:
                M[i][k] = M[k][i] = dot6(E, S, P.Fa[k])
            if k != i:
                Dq[k][i] = dot6(E, P.Fa[k], P.dAdq[i]) + (0 if P.dVdq[i] is None else dot6(E, P.Ft[k], P.dVdq[i]))
                Dv[k][i] = dot6(E, P.Fa[k], P.dAdv[i]) + dot6(E, P.Ft[k], S)
    return Dq, Dv, M


def subtree_lists(tree: Tree) -> list:
    """``[i and its descendants, in order]`` for every body ``i``."""
    return [[k for k in range(i, tree.nb) if i in tree.ancestors(k)] for i in range(tree.nb)]


def rnea_derivatives(tree: Tree, q, qd, qdd, gravity=True, mass_matrix=True, kin=None, world=None, bias=None):
    """``(tau, dtau_dq, dtau_dqd, M)`` of the rigid bodies at ``(q, qd, qdd)`` (lists over the
    coordinates; ``M`` is None when ``mass_matrix=False``). No motor inertia, no friction: the passes
    (:func:`rnea_passes`, ``bias`` its :class:`Bias`), then the pairing (:func:`pair`)."""
    P = rnea_passes(tree, q, qd, qdd, gravity, kin, world, bias)
    Dq, Dv, M = pair(tree, P, mass_matrix)
    proj = tree.project_matrix
    return tree.project(P.tau), proj(Dq), proj(Dv), (None if M is None else proj(M))


# ----------------------------------------------------------------------------
# the inverse mass matrix


def _col(x):
    """A pair of 3-vectors -> a list of six scalars."""
    return [x[0][k, 0] for k in range(3)] + [x[1][k, 0] for k in range(3)]


def _inertia_rows(E, Y):
    """The 6x6 matrix of a spatial inertia as nested lists of scalars (symmetric)."""
    m, hv, Io = Y.m, Y.h, Y.Io
    hx, hy, hz = hv[0, 0], hv[1, 0], hv[2, 0]
    H = [[0, -hz, hy], [hz, 0, -hx], [-hy, hx, 0]]
    rows = [[m if r == c else 0 for c in range(3)] + [-H[r][c] for c in range(3)] for r in range(3)]
    rows += [[H[r][c] for c in range(3)] + [Io[r, c] for c in range(3)] for r in range(3)]
    return rows


def _dot(a, b):
    return sum((x * y for x, y in zip(a, b)), 0)


def minverse(tree: Tree, q, armature=None, kin=None, world=None):
    """``M^-1`` (nested lists, symmetric) of ``M_rb + diag(armature)`` (``armature``: per coordinate), by the recursion of Carpentier
    (2018): a backward pass of articulated inertias in world coordinates and a forward pass, O(n^2)."""
    E = tree.E
    if tree.chain.mimic:          # the coupling of mimic joints is not a tree's: invert M = L D L^T
        Mq = crba(tree, q, kin if kin is not None else (world.kin if world is not None else None))
        for k in range(tree.n):
            if armature is not None and not E.is_zero(armature[k]):
                Mq[k][k] = Mq[k][k] + armature[k]
        return ldl_inverse(Mq)
    W = world_state(tree, q, None, kin, world)
    bodies, nb = tree.bodies, tree.nb
    IA = [_inertia_rows(E, W.Y[i]) for i in range(nb)]
    S = [_col(W.S[i]) for i in range(nb)]
    Minv = [[0] * nb for _ in range(nb)]
    F = [None] * nb                       # F[k]: the force column of k accumulated up its path
    UD = [None] * nb
    for i in range(nb - 1, -1, -1):
        Si, A = S[i], IA[i]
        U = [_dot(A[r], Si) for r in range(6)]
        D = _dot(Si, U)
        if armature is not None and not E.is_zero(armature[i]):
            D = D + armature[i]
        Dinv = 1 / D
        UD[i] = [u * Dinv for u in U]
        Minv[i][i] = Dinv
        sub = W.subtree[i]
        for k in sub[1:]:
            Minv[i][k] = -Dinv * _dot(Si, F[k])
        par = bodies[i].parent
        if par < 0:
            continue
        for k in sub:
            col = [u * Minv[i][k] for u in U]
            F[k] = col if k == i else [x + y for x, y in zip(F[k], col)]
        Ap = IA[par]
        for r in range(6):
            for c in range(r, 6):
                d = A[r][c] - UD[i][r] * U[c]
                Ap[r][c] = Ap[r][c] + d
                if c != r:
                    Ap[c][r] = Ap[r][c]
    Fw = [None] * nb                      # Fw[i][k], k >= i: S_j Minv[j][k] summed over the support of i
    has_children = [len(W.subtree[i]) > 1 for i in range(nb)]
    for i in range(nb):
        par = bodies[i].parent
        for k in range(i, nb):
            if par >= 0:
                Minv[i][k] = Minv[i][k] - _dot(UD[i], Fw[par][k])
        if has_children[i]:
            Fw[i] = {}
            for k in range(i, nb):
                col = [s * Minv[i][k] for s in S[i]]
                Fw[i][k] = col if par < 0 else [x + y for x, y in zip(col, Fw[par][k])]
    for i in range(nb):
        for k in range(i + 1, nb):
            Minv[k][i] = Minv[i][k]
    return Minv


def ldl_inverse(M):
    """``M^-1`` (nested lists, symmetric) of a symmetric positive definite ``M`` from ``M = L D L^T``:
    ``M^-1 = X^T D^-1 X`` with ``X = L^-1`` (unit lower triangular), about ``n^3 / 2`` products."""
    n = len(M)
    L, D = ldl_factor(M)
    X = [[1 if i == j else 0 for j in range(n)] for i in range(n)]
    for j in range(n):
        for i in range(j + 1, n):
            X[i][j] = -(L[i][j] + sum((L[i][k] * X[k][j] for k in range(j + 1, i)), 0))
    Dinv = [1 / d for d in D]
    Y = [[X[k][j] * Dinv[k] for j in range(n)] for k in range(n)]
    out = [[0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            out[i][j] = out[j][i] = sum((X[k][i] * Y[k][j] for k in range(j, n)), 0)
    return out


__all__ = ["BodyVectors", "Motions", "Bias", "rnea_passes", "pair", "subtree_lists", "World", "world_state", "frame_placements", "motion_to_parent", "rnea_derivatives", "minverse", "ldl_inverse"]
