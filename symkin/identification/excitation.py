"""Excitation trajectories: finite Fourier series that make the base regressor well conditioned.

Each joint follows Swevers' periodic trajectory (period ``T``, ``omega = 2 pi / T``, ``K`` harmonics)::

    q_i(t) = q0_i + sum_l [ a_il / (omega l) sin(omega l t) - b_il / (omega l) cos(omega l t) ]
    qd_i   = sum_l [ a_il cos(omega l t) + b_il sin(omega l t) ]
    qdd_i  = sum_l omega l [ -a_il sin(omega l t) + b_il cos(omega l t) ]

The coefficients ``(q0, a, b)`` (``n (2K + 1)`` numbers) are chosen by CasADi/IPOPT (exact
gradients by automatic differentiation, a limited-memory Hessian) to minimise

    J = ( log tr C^8 + log tr C^-8 ) / 8  ~  log(l_max / l_min) = 2 log cond(W D),

``C = D W^T W D`` the correlation matrix of the base regressor ``W`` stacked over ``samples`` points
of the period (``D`` scales ``W``'s columns to unit norm; ``l`` its eigenvalues): a smooth stand-in
for the condition number that is reported (``-log det C`` ranked the Panda's trajectories poorly
by it). ``criterion="logdet"`` minimises ``-log det C`` instead (D-optimality: the smallest volume
of the parameters' confidence ellipsoid, what the estimate's accuracy depends on; ``det C <= 1``,
equal when the columns are orthogonal).
In the criterion each Coulomb column ``sign(qd)`` is the smooth ``tanh(qd / w)``, ``w`` 2 % of the
joint's speed cap: the sign made the criterion jump wherever a sample's speed crossed zero, IPOPT
backtracked up to twenty times per step and stopped in ``Error_In_Step_Computation``.
Constraints, linear in the coefficients, at ``8 K`` points per period (at least 40): positions within
the joint limits (less a 5 % margin of the range; +-pi where a joint has none), speeds within the
velocity limits (or ``max_velocity``), accelerations within ``max_acceleration``, and rest at ``t = 0``
(``qd = qdd = 0``, hence also at ``t = T``), so the robot can start the trajectory from standstill
and repeat it. The output grid is finer: where a joint's motion exceeds a limit between the
constraint points, that joint's motion is scaled down to it (:func:`_shrink`). IPOPT starts from
``starts`` seeded random coefficients (default ``6 // n``, at least 1); the start whose written
trajectory (at ``rate``, the exact sign) has the smallest condition number is kept.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model import JointType
from .linalg import one_blas_thread


@dataclass
class Excitation:
    """An optimised trajectory: ``coefficients`` (``2K + 1`` rows: ``q0``, ``a_1..a_K``, ``b_1..b_K``;
    one column per joint), its period and harmonics, and ``cond`` (of the unit-column base regressor
    over the samples of :meth:`sample` at the requested rate)."""
    coefficients: np.ndarray
    period: float
    harmonics: int
    cond: float = math.nan
    objective: float = math.nan

    def basis(self, t):
        """``(Pq, Pv, Pa)``: the ``(len(t), 2K + 1)`` matrices with ``q = Pq coefficients`` etc."""
        return fourier_basis(np.asarray(t, float), self.period, self.harmonics)

    def sample(self, rate):
        """``(t, q, qd, qdd)`` over one period at ``rate`` Hz (``t = 0, 1/rate, ...``, ``T`` excluded)."""
        N = max(round(self.period * rate), 1)
        t = np.arange(N) / float(rate)
        Pq, Pv, Pa = self.basis(t)
        c = self.coefficients
        return t, Pq @ c, Pv @ c, Pa @ c


def fourier_basis(t, period, K):
    w = 2 * math.pi / period
    l = w * np.arange(1, K + 1)
    S, C = np.sin(np.outer(t, l)), np.cos(np.outer(t, l))
    one, zero = np.ones((len(t), 1)), np.zeros((len(t), 1))
    return (np.hstack([one, S / l, -C / l]), np.hstack([zero, C, S]), np.hstack([zero, -S * l, C * l]))


def limits(robot, max_velocity=None, max_acceleration=5.0, margin=0.05):
    """``(lower, upper, vmax, amax)`` per joint (see the module docstring)."""
    lo, hi, v = [], [], []
    for j in robot.coordinates:
        span = (-math.pi, math.pi) if j.type is not JointType.PRISMATIC else (-0.5, 0.5)
        a = span[0] if j.lower is None or not math.isfinite(j.lower) else float(j.lower)
        b = span[1] if j.upper is None or not math.isfinite(j.upper) else float(j.upper)
        m = margin * (b - a)
        lo.append(a + m)
        hi.append(b - m)
        vl = float(j.velocity_limit) if j.velocity_limit else None
        v.append(min(x for x in (vl, max_velocity) if x is not None) if (vl or max_velocity) else 1.0)
    n = robot.n
    return np.array(lo), np.array(hi), np.array(v), np.full(n, float(max_acceleration))


#: points per period of the highest harmonic at which the limits are imposed during the optimisation
#: (the output is then checked, and shrunk if needed, on its own finer grid)
CONSTRAINT_POINTS = 8
#: width of the smooth Coulomb column ``tanh(qd / w)`` of the criterion, as a fraction of the speed cap
COULOMB_WIDTH = 0.02
#: IPOPT's convergence tolerance (the criterion is about 2 log cond: 1e-3 moves cond by 0.05 %)
TOLERANCE = 1e-3
#: the default optimisation points per period (at least; 3 per base parameter and joint beyond)
SAMPLES = 80
#: the default number of starts is this divided by the joint count (at least 1)
START_BUDGET = 6
#: what excite can minimise (see the module docstring)
CRITERIA = ("cond", "logdet")


def excite(robot, harmonics=5, period=10.0, rate=500.0, seed=0, starts=None, samples=None,
           max_velocity=None, max_acceleration=5.0, max_iter=300, friction=True, rotor=True,
           criterion="cond") -> Excitation:
    """Optimise an excitation trajectory for ``robot`` (see the module docstring)."""
    import casadi as ca

    from .base_parameters import base_parameters
    from .regressor import smooth_coulomb_function
    if harmonics < 1 or period <= 0 or rate <= 0:
        raise InputError("--harmonics must be at least 1, --period and --rate positive")
    if criterion not in CRITERIA:
        raise InputError(f"criterion {criterion!r}: one of {', '.join(CRITERIA)}")
    if robot.free_parameters:
        names = ", ".join(map(str, robot.free_parameters))
        raise InputError(f"parameters {names} have no value; give them with --param NAME=VALUE")
    n, K = robot.n, int(harmonics)
    lo, hi, vmax, amax = limits(robot, max_velocity, max_acceleration)
    if np.any(hi <= lo):
        raise InputError("a joint's limits leave no room to move (upper <= lower after the 5 % margin)")
    B = base_parameters(robot, numeric=True, friction=friction, rotor=rotor, exact=False)
    b = B.count
    Ns = samples or max(SAMPLES, 3 * -(-b // n))
    starts = default_starts(robot.n) if starts is None else starts
    t_opt = (np.arange(Ns) + 0.5) * period / Ns
    f = smooth_coulomb_function(robot, COULOMB_WIDTH * vmax)
    u = f.sx_in()
    rows = ca.Function("rows", u, [f(*u)[:, B.independent].T])     # Y_b^T of one state: (b, n)
    x = ca.MX.sym("x", (2 * K + 1) * n)
    X = ca.reshape(x, 2 * K + 1, n)
    Pq, Pv, Pa = fourier_basis(t_opt, period, K)
    Wt = rows.map(Ns, "serial")(ca.mtimes(ca.DM(Pq), X).T, ca.mtimes(ca.DM(Pv), X).T, ca.mtimes(ca.DM(Pa), X).T)
    A = ca.mtimes(Wt, Wt.T)                      # W^T W of the regressor stacked over the Ns samples
    d = 1 / ca.sqrt(ca.diag(A) + 1e-300)
    C = A * ca.mtimes(d, d.T)                    # the correlation matrix: unit diagonal
    if criterion == "cond":
        P, Q = C, ca.inv(C)
        for _ in range(3):
            P, Q = ca.mtimes(P, P), ca.mtimes(Q, Q)
        obj = (ca.log(ca.trace(P)) + ca.log(ca.trace(Q))) / 8     # ~ log(l_max / l_min) = 2 log cond
    else:                                        # D-optimal: det C <= 1, equal when the columns are orthogonal
        obj = -ca.log(ca.det(C))
    # linear constraints on a grid of CONSTRAINT_POINTS per period of the highest harmonic, and rest at t = 0
    Nc = max(CONSTRAINT_POINTS * K, 40)
    tc = np.arange(Nc) * period / Nc
    Cq, Cv, Ca = fourier_basis(tc, period, K)
    _, Rv, Ra = fourier_basis(np.zeros(1), period, K)
    g = [ca.vec(ca.mtimes(ca.DM(Cq), X)), ca.vec(ca.mtimes(ca.DM(Cv), X)), ca.vec(ca.mtimes(ca.DM(Ca), X)),
         ca.vec(ca.mtimes(ca.DM(Rv), X)), ca.vec(ca.mtimes(ca.DM(Ra), X))]
    lbg = np.concatenate([np.repeat(lo, Nc), np.repeat(-vmax, Nc), np.repeat(-amax, Nc), np.zeros(2 * n)])
    ubg = np.concatenate([np.repeat(hi, Nc), np.repeat(vmax, Nc), np.repeat(amax, Nc), np.zeros(2 * n)])
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter),
            "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": TOLERANCE}
    solver = ca.nlpsol("excite", "ipopt", {"x": x, "f": obj, "g": ca.vertcat(*g)}, opts)
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(max(1, int(starts))):
        x0 = _start(rng, n, K, period, lo, hi, vmax, amax)
        sol = solver(x0=x0, lbg=lbg, ubg=ubg)
        val = float(sol["f"])
        if not math.isfinite(val):
            continue
        coef = np.asarray(sol["x"], float).reshape(n, 2 * K + 1).T
        coef[1:] *= _shrink(coef, period, K, rate, lo, hi, vmax, amax)
        ex = Excitation(coef, float(period), K, objective=val)
        ex.cond = condition_number(robot, ex, rate, B)
        rank = (ex.cond, ex.objective) if criterion == "cond" else (ex.objective, ex.cond)
        if best is None or rank < best[0]:
            best = (rank, ex)                    # "cond": the start whose written trajectory is best conditioned
    if best is None:
        raise InputError("the excitation optimisation found no feasible trajectory; loosen the limits "
                         "(--max-velocity, --max-acceleration) or change --period")
    ex = best[1]
    return ex


def default_starts(n) -> int:
    """The default number of random starts for ``n`` joints: :data:`START_BUDGET` ``// n``, at least 1
    (an iteration costs about ``n`` times as much on a longer arm)."""
    return max(1, START_BUDGET // max(int(n), 1))


def _shrink(coef, period, K, rate, lo, hi, vmax, amax):
    """Per joint, the factor (at most 1) of its motion that brings it within its limits on the output
    grid too (the optimisation constrains a coarser one; each joint's limits involve its own
    coefficients alone)."""
    t = np.arange(max(round(period * rate), 1)) / float(rate)
    Pq, Pv, Pa = fourier_basis(t, period, K)
    q0 = coef[0]
    motion = coef.copy()
    motion[0] = 0
    dq = Pq @ motion
    s = np.ones(coef.shape[1])
    for peak, cap in ((np.max(np.abs(Pv @ motion), axis=0), vmax), (np.max(np.abs(Pa @ motion), axis=0), amax),
                      (np.max(dq, axis=0), hi - q0), (np.max(-dq, axis=0), q0 - lo)):
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.minimum(s, np.where(peak > cap, cap / peak * (1 - 1e-9), 1.0))
    return s


def _start(rng, n, K, period, lo, hi, vmax, amax):
    """Random coefficients well inside the limits, at rest at ``t = 0`` (a feasible start)."""
    X = np.zeros((2 * K + 1, n))
    X[0] = (lo + hi) / 2
    a = rng.normal(size=(K, n))
    a -= a.mean(axis=0)                       # sum_l a_l = 0: qd(0) = 0
    bb = rng.normal(size=(K, n))
    bb -= np.outer(np.arange(1, K + 1), (np.arange(1, K + 1) @ bb)) / np.sum(np.arange(1, K + 1) ** 2)
    Pq, Pv, Pa = fourier_basis(np.linspace(0, period, 200), period, K)
    X[1:K + 1], X[K + 1:] = a, bb
    # scale the motion to a third of what the limits allow
    Xm = X.copy()
    Xm[0] = 0
    s = np.inf
    for P, cap in ((Pq, (hi - lo) / 2), (Pv, vmax), (Pa, amax)):
        peak = np.max(np.abs(P @ Xm), axis=0)
        s = min(s, float(np.min(cap / np.maximum(peak, 1e-12))))
    X[1:] *= s / 3
    return X.T.reshape(-1)


def condition_number(robot, ex, rate, B=None) -> float:
    """``cond`` of the unit-column base regressor over the trajectory sampled at ``rate``."""
    from .base_parameters import base_parameters
    from .regressor import joint_frame_function, stacked
    B = B or base_parameters(robot, numeric=True, exact=False)
    _, q, qd, qdd = ex.sample(rate)
    W = stacked(robot, q, qd, qdd, quantity=joint_frame_function(robot))[:, B.independent]
    if W.size == 0 or not np.all(np.isfinite(W)):
        raise InputError(f"{robot.name}: the regressor along the trajectory is not finite (an overflow of the "
                         f"model's lengths or of the motion); its condition number is undefined")
    W = W / np.maximum(np.linalg.norm(W, axis=0), 1e-300)
    with one_blas_thread():                      # a tall SVD on a busy machine (see .linalg.gram)
        s = np.linalg.svd(W, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf
