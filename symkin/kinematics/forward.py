"""Forward kinematics: the pose of every frame, and the product of exponentials."""
from __future__ import annotations

from ..joints import placement

from .. import lie
from .chain import Chain


def joint_motion(chain: Chain, i: int, qi):
    """``exp([xi_i] q_i)``; the common DH cases are written out so SymPy stays clean. A multi-DoF
    joint's first body moves by the joint's placement (:func:`symkin.joints.placement` of its ``nq``
    entries ``qi``), its other bodies not at all."""
    m = chain.multi[i]
    if m is not None:
        if m[1] > 0:
            return chain.E.eye(4)
        return lie.transform(*placement(chain.E, m[0], qi), chain.E)
    return lie.exp_twist(chain.twist[i], qi, chain.E)


def body_poses(chain: Chain, q):
    """``(joint_frames, link_frames)``: the world pose of every body's joint frame (before its motion,
    where its twist is given) and link frame (after it; DH frame i for DH robots).

    With CasADi SX symbols ``q`` the poses are built once per chain and ``q`` and reused (SX graphs are
    values: a function built from shared poses has the instructions of one built from fresh ones)."""
    symbolic = chain.E.is_symbols(q)
    if symbolic:
        for q_seen, jf, lf in chain.sx_poses:
            if q_seen is q:
                return list(jf), list(lf)
    jf, lf = _body_poses(chain, q)
    if symbolic:
        chain.sx_poses.append((q, tuple(jf), tuple(lf)))
    return jf, lf


def _body_poses(chain: Chain, q):
    qb = chain.body_values(q)
    joint_frames, link_frames = [], []
    for i in range(chain.nb):
        p = chain.parent[i]
        T = (chain.base if p < 0 else link_frames[p]) @ chain.pre[i]
        A = T @ joint_motion(chain, i, qb[i])
        # a multi-DoF joint's S is constant in its child frame (after the motion); a 1-DoF twist in both
        joint_frames.append(A if chain.multi[i] is not None else T)
        link_frames.append(A @ chain.post[i])
    return joint_frames, link_frames


def frame_pose(chain: Chain, link_frames, link=None):
    """``T_world_link`` of a named frame (``None``: the single tip) from the bodies' link frames."""
    b, offset = chain.frame(link)
    return (chain.base if b < 0 else link_frames[b]) @ offset


def frames(chain: Chain, q, link=None):
    """Poses in the world of every frame of the robot.

    Returns ``(joint_frames, link_frames, T_world_link)``: per body (moving joint) the frame in
    which its twist is given (before its motion) and the frame of the link it moves, and the pose
    of the named frame ``link`` (default: the single tip, the tool).
    """
    jf, lf = body_poses(chain, q)
    return jf, lf, frame_pose(chain, lf, link)


def forward_kinematics(chain: Chain, q, link=None):
    """``T_world_link(q)`` (default: the tool), 4x4."""
    return frames(chain, q, link)[2]


def space_twists(chain: Chain, joint_frames):
    """Spatial twists ``S_i = Ad(T_world_jointframe_i) xi_i`` (world axes, at the world origin)."""
    E = chain.E
    return [lie.adjoint(Tj, E) @ chain.twist[i] for i, Tj in enumerate(joint_frames)]


def screw_axes(chain: Chain, form="space", link=None):
    """``(M, [S_1..S_n])`` (space form) or ``(M, [B_1..B_n])`` (body form) at the home pose q = 0.

    ``T(q) = exp([S_1] q_1) ... exp([S_n] q_n) M = M exp([B_1] q_1) ... exp([B_n] q_n)``
    with ``B_i = Ad(M^-1) S_i`` (Lynch & Park, chapter 4); ``M`` is the home pose of ``link`` (default:
    the tool), and coordinates that do not move it have a zero screw.
    """
    E = chain.E
    if chain.mimic:
        raise ValueError("the product-of-exponentials form needs one screw per coordinate; "
                         "this robot has mimic joints")
    jf, _, M = frames(chain, [0] * chain.n, link)
    S_body = space_twists(chain, jf)
    support = set(chain.support[chain.frame(link)[0]]) if chain.frame(link)[0] >= 0 else set()
    S = [S_body[i] if i in support else E.zeros(6, 1) for i in range(chain.nb)]
    if form == "space":
        return M, S
    if form != "body":
        raise ValueError(f"unknown PoE form {form!r}; pick space or body")
    AdMinv = lie.adjoint(lie.se3_inverse(M, E), E)
    return M, [AdMinv @ s for s in S]


def poe_forward_kinematics(chain: Chain, q, form="space", link=None):
    """FK by the product of exponentials in the space or the body form (equals :func:`forward_kinematics`)."""
    E = chain.E
    M, axes = screw_axes(chain, form, link)
    P = E.eye(4)
    for i, xi in enumerate(axes):
        P = P @ lie.exp_twist(xi, q[i], E)
    return P @ M if form == "space" else M @ P
