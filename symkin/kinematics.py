"""Forward kinematics, Jacobians, singularities, manipulability and statics.

Written once against :mod:`symkin.engines`: each function takes a :class:`Chain` (the
robot's constants converted into one engine) and joint vectors of that engine.

Frames (CONTRACT section 1), all Jacobians 6 x n with rows ``[v; w]``:

* ``base``  -- velocity of the tool origin and angular velocity, in world axes
  (Spong's geometric Jacobian; Pinocchio ``LOCAL_WORLD_ALIGNED``);
* ``space`` -- the spatial Jacobian ``J_s`` of the product of exponentials (Pinocchio ``WORLD``);
* ``body``  -- the body Jacobian ``J_b``, in tool axes (Pinocchio ``LOCAL``).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import lie
from .choices import Choice
from .engines import CASADI, SYMPY, Engine
from .expr import SpecError, as_expr
from .model import JointType, Robot


class Frame(Choice):
    BASE = "base"
    SPACE = "space"
    BODY = "body"

    @classmethod
    def what(cls):
        return "Jacobian frame"


class EulerConvention(Choice):
    ZYZ = "zyz"
    RPY = "rpy"

    @classmethod
    def what(cls):
        return "Euler-angle convention"


@dataclass
class ChainLink:
    mass: object
    com: object       # 3x1 in the link frame
    inertia: object   # 3x3 about the COM, link axes


@dataclass
class Chain:
    """A robot's constants in one engine (see :func:`compile_chain`)."""
    E: Engine
    n: int
    types: list
    pre: list
    twist: list
    post: list
    base: object
    tool: object
    gravity: object
    links: list
    motor_inertia: list
    gear_ratio: list
    viscous: list
    coulomb: list


def compile_chain(robot: Robot, E: Engine, symbols: dict | None = None, numeric: bool = False) -> Chain:
    """Convert the robot's SymPy constants into engine ``E``.

    ``symbols`` maps SymPy parameter symbols to engine values (CasADi); with
    ``numeric=True`` the spec's parameter values are substituted first (SymPy then
    keeps only the parameters without a value symbolic).
    """
    subs = robot.parameter_values if (numeric or E is not SYMPY) else {}

    def conv(x, where):
        x = as_expr(x) if not isinstance(x, sp.MatrixBase) else x
        if subs:
            orig, x = x, x.subs(subs)
            _check_real(orig, x, where, subs)
        return E.const(x, symbols)

    js = robot.joints
    return Chain(
        E=E, n=len(js), types=[j.type for j in js],
        pre=[conv(j.pre, f"joint {j.name!r}") for j in js], twist=[conv(j.twist, f"joint {j.name!r}") for j in js],
        post=[conv(j.post, f"joint {j.name!r}") for j in js],
        base=conv(robot.base, "base"), tool=conv(robot.tool, "tool"), gravity=conv(robot.gravity, "gravity"),
        links=[ChainLink(conv(j.link.mass, f"link of joint {j.name!r}"), conv(j.link.com, f"link of joint {j.name!r}"),
                         conv(j.link.inertia, f"link of joint {j.name!r}")) for j in js],
        motor_inertia=[conv(j.motor_inertia, f"motor of joint {j.name!r}") for j in js],
        gear_ratio=[conv(j.gear_ratio, f"motor of joint {j.name!r}") for j in js],
        viscous=[conv(j.viscous, f"friction of joint {j.name!r}") for j in js],
        coulomb=[conv(j.coulomb, f"friction of joint {j.name!r}") for j in js],
    )


def _check_real(orig, x, where, subs):
    """A constant whose parameters have values must come out a real, finite number."""
    pairs = zip(orig, x) if isinstance(x, sp.MatrixBase) else [(orig, x)]
    for o, e in pairs:
        if not e.is_number or e.is_extended_real and e.is_finite:
            continue
        z = complex(e) if not e.has(sp.zoo, sp.nan, sp.oo, -sp.oo) else complex("nan")
        if z.imag == 0 and abs(z.real) < float("inf"):
            continue
        used = ", ".join(f"{k} = {float(subs[k]):g}" for k in sorted(o.free_symbols & set(subs), key=str))
        raise SpecError(f"{where}: {o} is {e} with {used}, not a real finite number")


# ----------------------------------------------------------------------------
# forward kinematics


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


# ----------------------------------------------------------------------------
# Jacobians


def space_twists(chain: Chain, joint_frames):
    """Spatial twists ``S_i = Ad(T_world_jointframe_i) xi_i`` (world axes, at the world origin)."""
    E = chain.E
    return [lie.adjoint(Tj, E) @ chain.twist[i] for i, Tj in enumerate(joint_frames)]


def space_jacobian_of(chain: Chain, S, upto=None):
    """6 x n spatial Jacobian from the twists, with columns past ``upto`` zero."""
    E = chain.E
    cols = [S[i] if (upto is None or i <= upto) else E.zeros(6, 1) for i in range(chain.n)]
    return E.hstack(cols) if cols else E.zeros(6, 0)


def change_point(E, J_s, p):
    """Spatial (world-origin) Jacobian -> velocity of world point ``p`` and w, in world axes."""
    return E.vstack([J_s[0:3, :] - lie.hat(p, E) @ J_s[3:6, :], J_s[3:6, :]])


def jacobian(chain: Chain, q, frame="base"):
    """The 6 x n Jacobian of the tool frame in ``frame`` (``base``, ``space`` or ``body``)."""
    frame = Frame.parse(frame)
    E = chain.E
    jf, _, T = frames(chain, q)
    J_s = space_jacobian_of(chain, space_twists(chain, jf))
    if frame is Frame.SPACE:
        return J_s
    if frame is Frame.BASE:
        return change_point(E, J_s, T[0:3, 3:4])
    return lie.adjoint(lie.se3_inverse(T, E), E) @ J_s


def link_jacobians(chain: Chain, q):
    """For every link i: ``(T_world_i, J_s^i)`` with the spatial Jacobian of link i (zero past i)."""
    jf, lf, _ = frames(chain, q)
    S = space_twists(chain, jf)
    return [(lf[i], space_jacobian_of(chain, S, upto=i)) for i in range(chain.n)]


def analytic_jacobian(chain: Chain, q, convention="rpy"):
    """``J_a = diag(I, B(phi)^-1) J_base`` for Euler-angle rates (``rpy`` or ``zyz``).

    Rows: ``[x_dot, y_dot, z_dot, phi_dot...]`` with the angles of
    :func:`symkin.lie.matrix_to_rpy` / :func:`symkin.lie.matrix_to_zyz`.
    Singular where ``B`` is (pitch = +-pi/2 for rpy, theta = 0, pi for zyz).
    """
    E = chain.E
    convention = EulerConvention.parse(convention)
    T = forward_kinematics(chain, q)
    J = jacobian(chain, q, Frame.BASE)
    if convention is EulerConvention.RPY:
        ang = lie.matrix_to_rpy(T[0:3, 0:3], E)
        B = lie.rpy_rate_matrix(*ang, engine=E)
    else:
        ang = lie.matrix_to_zyz(T[0:3, 0:3], E)
        B = lie.zyz_rate_matrix(*ang, engine=E)
    Binv = _inv3(E, B)
    return E.vstack([J[0:3, :], Binv @ J[3:6, :]])


def _inv3(E, B):
    if E is SYMPY:
        return sp.simplify(B.inv())
    if E is CASADI:
        import casadi as ca
        return ca.inv(B)
    import numpy as np
    return np.linalg.inv(B)


def time_derivative(E, J, q, qd):
    """``d/dt J(q) = sum_k dJ/dq_k qd_k`` by differentiation."""
    r, c = E.shape(J)
    flat = E.column([J[i, j] for i in range(r) for j in range(c)])
    d = E.jacobian(flat, q) @ qd
    return E.matrix([[d[i * c + j, 0] for j in range(c)] for i in range(r)])


def jacobian_derivative(chain: Chain, q, qd, frame="base"):
    """``J_dot(q, qd)`` of :func:`jacobian` in ``frame``; ``J_dot qd + J qdd`` is the tool acceleration."""
    return time_derivative(chain.E, jacobian(chain, q, frame), q, qd)


def task_rows(J):
    """Indices of the rows of a (SymPy) Jacobian that are not identically zero."""
    return [i for i in range(J.shape[0]) if any(sp.simplify(J[i, j]) != 0 for j in range(J.shape[1]))]


def reduced_jacobian(J, rows=None):
    """The square (or task) part of ``J`` used for det J and manipulability.

    ``rows`` picks rows explicitly; by default the rows that are not identically zero,
    and, when more remain than joints, the first ``n`` of them (linear rows first),
    which gives the textbook ``J_v`` of planar arms.
    """
    n = J.shape[1]
    if rows is None:
        rows = task_rows(J)
        if len(rows) > n:
            rows = rows[:n]
    return J.extract(list(rows), list(range(n))), list(rows)


def jacobian_determinant(J, rows=None):
    """``det`` of the square part of a SymPy Jacobian, factored (2R arm: ``a1 a2 sin(q2)``)."""
    Jr, _ = reduced_jacobian(J, rows)
    if Jr.shape[0] != Jr.shape[1]:
        raise ValueError(f"the Jacobian's task part is {Jr.shape[0]}x{Jr.shape[1]}, not square; pick rows")
    d = sp.trigsimp(sp.simplify(Jr.det(method="berkowitz")))
    return sp.factor(d)


def singular_configurations(det, q):
    """Solve ``det J = 0`` factor by factor: ``{factor: [{q_i: value}, ...]}``."""
    out = {}
    _, factors = sp.factor_list(det)
    qs = set(q)
    for f, _ in factors:
        if not (f.free_symbols & qs):
            continue
        sols = []
        for qi in [s for s in q if s in f.free_symbols]:
            ab = first_harmonic(f, qi) if len(f.free_symbols & qs) == 1 else None
            if ab is not None:      # A sin q + B cos q = 0: q = atan2(-B, A) and that + pi
                A, B = ab
                sols.extend([{qi: sp.atan2(-B, A)}, {qi: sp.atan2(B, -A)}])
                continue
            try:
                vals = sp.solve(f, qi)
            except NotImplementedError:
                vals = []
            sols.extend({qi: v} for v in vals)
        out[f] = sols
    return out


def first_harmonic(expr, q):
    """``(A, B)`` when ``expr`` is ``A sin(q) + B cos(q)`` with both nonzero, else ``None``."""
    s, c = sp.Dummy("s"), sp.Dummy("c")
    e = sp.expand(sp.expand_trig(expr)).xreplace({sp.sin(q): s, sp.cos(q): c})
    if e.has(q):
        return None
    try:
        poly = sp.Poly(e, s, c)
    except sp.PolynomialError:
        return None
    A, B = poly.coeff_monomial(s), poly.coeff_monomial(c)
    if poly.total_degree() != 1 or poly.coeff_monomial(1) != 0 or A == 0 or B == 0:
        return None
    return A, B


def singular_plane(robot, factor, samples: int = 6, seed: int = 0, tol: float = 1e-9):
    """Explain a singular factor ``f(q)`` geometrically, if it is one of the common kind:
    ``f = c * (e · (o_k - o_j))`` for a frame origin ``o_k``, the origin ``o_j`` and an axis ``e`` of
    an earlier frame, so ``f = 0`` exactly when ``o_k`` lies in that plane, and the plane holds at
    least two joint axes (the shoulder singularity of the Puma 560 and the UR5: the wrist point in
    the plane of the axes of joints 1 and 2).

    Checked numerically at seeded random configurations (parameters at their values). Returns
    ``(k, same_point_frames, joints)`` with 1-based frame and joint numbers, or ``None``.
    """
    import numpy as np
    f = factor.subs(robot.parameter_values)
    if robot.free_parameters or f.free_symbols - set(robot.q) or not f.free_symbols:
        return None                     # parameters without values: nothing to evaluate the frames with
    fn = sp.lambdify(list(robot.q), f, "numpy")
    frames, Js = robot.numeric("frames"), robot.numeric("jacobian", frame="space")
    base = np.asarray(robot.base.subs(robot.parameter_values), dtype=float)
    rng = np.random.default_rng(seed)
    n = robot.n
    data = []
    for _ in range(samples):
        q = rng.uniform(-2.0, 2.0, n)
        F = np.asarray(frames(q))
        Ts = [base] + np.hsplit(F, F.shape[1] // 4)[:n]          # frames 0..n
        J = np.asarray(Js(q))
        axes = []
        for i in range(n):
            if robot.joints[i].type is not JointType.REVOLUTE:
                axes.append(None)
                continue
            w, v = J[3:, i], J[:3, i]
            axes.append((w, np.cross(w, v)))                     # direction, a point on the axis
        data.append((float(fn(*q)), Ts, axes))
    if min(abs(d[0]) for d in data) < 1e-6:
        return None
    for j in range(n):
        for a in range(3):
            hits = []
            for k in range(j + 1, n + 1):
                vals = [float(Ts[j][:3, a] @ (Ts[k][:3, 3] - Ts[j][:3, 3])) / fv for fv, Ts, _ in data]
                if abs(vals[0]) > tol and max(vals) - min(vals) <= tol * max(1.0, abs(vals[0])):
                    hits.append(k)
            if not hits:
                continue
            joints = []
            for i in range(n):
                inside = all(ax[i] is not None
                             and abs(Ts[j][:3, a] @ ax[i][0]) < tol
                             and abs(Ts[j][:3, a] @ (ax[i][1] - Ts[j][:3, 3])) < tol * max(1.0, np.abs(ax[i][1]).max())
                             for _, Ts, ax in data)
                if inside:
                    joints.append(i + 1)
            if len(joints) < 2:
                continue
            last = hits[-1]
            same = [k for k in hits if all(np.allclose(Ts[k][:3, 3], Ts[last][:3, 3], atol=tol) for _, Ts, _ in data)]
            k = same[0]
            return k, [x for x in same if x != k], joints
    return None


def manipulability(E, J):
    """Yoshikawa's ``w = sqrt(det(J J^T))`` of a (task) Jacobian."""
    JJ = J @ J.T
    if E is SYMPY:
        return sp.sqrt(JJ.det(method="berkowitz"))
    return E.sqrt(E.det(JJ))


def joint_torques(E, J, F):
    """Statics: the joint torques ``tau = J^T F`` that balance a wrench ``F = [f; m]``."""
    return J.T @ lie._col(E, F)



# ----------------------------------------------------------------------------
# product of exponentials, for any chain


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
