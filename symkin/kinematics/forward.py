"""Forward kinematics: the pose of every frame, and the product of exponentials."""
from __future__ import annotations

from .. import lie
from .chain import Chain


def joint_motion(chain: Chain, i: int, qi):
    """``exp([xi_i] q_i)``; the common DH cases are written out so SymPy stays clean."""
    return lie.exp_twist(chain.twist[i], qi, chain.E)


def frames(chain: Chain, q):
    """Poses in the world of every frame of the chain.

    Returns ``(joint_frames, link_frames, T_world_tool)``: ``joint_frames[i]`` is the
    frame in which joint i's twist is given (before its motion), ``link_frames[i]`` the
    frame of link i (the link joint i moves; DH frame i for DH robots).
    """
    T = chain.base
    joint_frames, link_frames = [], []
    for i in range(chain.n):
        T = T @ chain.pre[i]
        joint_frames.append(T)
        T = T @ joint_motion(chain, i, q[i]) @ chain.post[i]
        link_frames.append(T)
    return joint_frames, link_frames, T @ chain.tool


def forward_kinematics(chain: Chain, q):
    """``T_world_tool(q)``, 4x4."""
    return frames(chain, q)[2]


def space_twists(chain: Chain, joint_frames):
    """Spatial twists ``S_i = Ad(T_world_jointframe_i) xi_i`` (world axes, at the world origin)."""
    E = chain.E
    return [lie.adjoint(Tj, E) @ chain.twist[i] for i, Tj in enumerate(joint_frames)]


def screw_axes(chain: Chain, form="space"):
    """``(M, [S_1..S_n])`` (space form) or ``(M, [B_1..B_n])`` (body form) at the home pose q = 0.

    ``T(q) = exp([S_1] q_1) ... exp([S_n] q_n) M = M exp([B_1] q_1) ... exp([B_n] q_n)``
    with ``B_i = Ad(M^-1) S_i`` (Lynch & Park, chapter 4).
    """
    E = chain.E
    jf, _, M = frames(chain, [0] * chain.n)
    S = space_twists(chain, jf)
    if form == "space":
        return M, S
    if form != "body":
        raise ValueError(f"unknown PoE form {form!r}; pick space or body")
    AdMinv = lie.adjoint(lie.se3_inverse(M, E), E)
    return M, [AdMinv @ s for s in S]


def poe_forward_kinematics(chain: Chain, q, form="space"):
    """FK by the product of exponentials in the space or the body form (equals :func:`forward_kinematics`)."""
    E = chain.E
    M, axes = screw_axes(chain, form)
    P = E.eye(4)
    for i, xi in enumerate(axes):
        P = P @ lie.exp_twist(xi, q[i], E)
    return P @ M if form == "space" else M @ P
