"""Checks of a robot model at random states: the identities every correct model satisfies.

``check_model(robot)`` (CLI: ``symkin check ROBOT``) evaluates the robot's CasADi functions at
seeded random states within the joint limits and reports, for each identity, the worst
violation next to its tolerance:

* kinematics: ``R Rᵀ = I`` and ``det R = 1`` for every frame; the base Jacobian times ``q̇``
  equals the central finite difference of the forward kinematics (``v = ṗ``, ``[ω] = Ṙ Rᵀ``);
  the space and body Jacobians are the base one moved by the adjoint of the tool pose; ``J̇``
  equals the central difference of ``J`` along ``q̇``;
* dynamics (when the robot has mass): ``M`` symmetric and positive definite; ``Ṁ − 2C``
  skew-symmetric (``Ṁ`` differentiated exactly by CasADi); ``C q̇`` is the velocity part of the
  inverse dynamics; energy balance ``d/dt (K + P) = q̇ᵀ τ`` along the frictionless forward
  dynamics; forward dynamics inverts inverse dynamics (friction included); the Euler–Lagrange
  and recursive Newton–Euler ``τ`` agree.

On a robot with multi-DoF joints (a floating base, ball joints) the states have nq configuration
entries and nv velocities: the finite differences move ``q`` along the group (``integrate(q, ±h v)``),
``Ṁ`` and ``d/dt (K + P)`` take ``q̇`` from ``v`` (a quaternion's rate from the angular velocity), and
the Euler–Lagrange check is skipped (it differentiates in ``q``).

Errors are relative to the size of the quantity (``|a - b| / max(1, |b|)``); the tolerances say
what double precision leaves after a few hundred operations (1e-9), and what a central difference
with step 1e-6 leaves (1e-6). ``M`` counts as positive definite when ``λ_min / λ_max > 1e-12``.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import casadi as ca
import numpy as np

from . import lie
from .joints import sampling_box
from .limits import MAX_CHECK_JOINTS, MAX_LAGRANGE_CHECK_JOINTS

#: relative tolerance of identities evaluated in double precision
TOL = 1e-9
#: relative tolerance of the finite-difference check (central difference, step FD_STEP)
FD_TOL = 1e-6
FD_STEP = 1e-6
#: M counts as positive definite when its smallest eigenvalue exceeds this fraction of the largest
PD_TOL = 1e-12


#: the stable identifier of each check (``symkin check --json``: ``checks[k].id``), in report order
CHECK_IDS = ("rotations", "jacobian_fd", "jacobian_frames", "jacobian_dot_fd", "mass_symmetric",
             "mass_positive_definite", "mdot_2c_skew", "coriolis_velocity", "energy_balance",
             "forward_inverse_dynamics", "lagrange_newton_euler")


@dataclass
class Check:
    """One identity: the ``value`` found over the samples against ``bound``.

    ``id`` is stable (:data:`CHECK_IDS`; scripts select checks by it), ``name`` is for people.
    ``relation`` is ``"<="`` for a worst violation that must stay within a tolerance, ``">"`` for a
    smallest margin that must stay above one (the eigenvalues of ``M``). A value that is not finite
    fails the check (JSON gives it as ``null``); ``skipped`` checks pass and say why in ``detail``.
    """
    name: str
    passed: bool
    value: float
    bound: float
    relation: str = "<="
    detail: str = ""
    id: str = ""
    skipped: bool = False

    def as_dict(self) -> dict:
        d = asdict(self)
        d["value"] = self.value if np.isfinite(self.value) else None
        return {"id": d.pop("id"), **d}


@dataclass
class CheckReport:
    robot: str
    samples: int
    seed: int
    checks: list

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def as_dict(self) -> dict:
        return {"robot": self.robot, "passed": self.passed, "samples": self.samples, "seed": self.seed,
                "checks": [c.as_dict() for c in self.checks]}


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


def _check(ident, name, values, tol, detail=""):
    worst = float(np.max(values)) if len(values) else 0.0      # NaN propagates: a NaN fails
    return Check(name, bool(worst <= tol), worst, tol, "<=", detail, id=ident)


def random_states(robot, samples: int, seed: int):
    """``samples`` tuples ``(q, qd, qdd, tau)``: ``q`` uniform within the limits (a 2π-wide interval
    where a limit is infinite; with multi-DoF joints :meth:`~symkin.robot.Robot.random_configuration`,
    nq entries), the rest standard normal (nv entries)."""
    rng = np.random.default_rng(seed)
    n = robot.nv
    if robot.multi_dof:
        return [(robot.random_configuration(rng), rng.standard_normal(n), rng.standard_normal(n),
                 rng.standard_normal(n)) for _ in range(samples)]
    lo, hi = sampling_box(np.array(robot.lower), np.array(robot.upper))
    return [(rng.uniform(lo, hi), rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(n))
            for _ in range(samples)]


def _moved(robot, q, qd, h):
    """``q`` moved by ``h qd`` (``q + h qd``; with multi-DoF joints along the group, ``integrate``)."""
    return robot.integrate(q, h * qd) if robot.multi_dof else q + h * qd


def _rate(robot, q, qd):
    """``q̇`` of the velocity ``qd`` at ``q`` (CasADi): ``qd`` itself, or with multi-DoF joints the
    derivative of ``integrate(q, ε qd)`` at ε = 0 (a quaternion's rate from the angular velocity)."""
    if not robot.multi_dof:
        return qd
    eps = ca.SX.sym("eps")
    moved = robot.function("integrate")(q, eps * qd)
    return ca.substitute(ca.jacobian(moved, eps), eps, ca.SX(0))


def has_mass(robot) -> bool:
    values = robot.parameter_values
    for j in robot.joints:
        m, inertia = j.link.mass.subs(values), j.link.inertia.subs(values)
        if m != 0 or any(x != 0 for x in inertia) or j.motor_inertia.subs(values) != 0:
            return True
    return False


def check_model(robot, samples: int = 20, seed: int = 0) -> CheckReport:
    """All the checks of the module docstring, at ``samples`` seeded random states."""
    if robot.free_parameters:
        names = ", ".join(str(s) for s in robot.free_parameters)
        raise ValueError(f"{robot.name} has parameters without a value ({names}); give them values "
                         f"(--param NAME=VALUE, or robot.with_parameters)")
    if samples < 1:
        raise ValueError("samples must be at least 1")
    if robot.n > MAX_CHECK_JOINTS:
        raise ValueError(f"{robot.name} has {robot.n} joints; symkin check runs on at most {MAX_CHECK_JOINTS} "
                         f"(its cost grows as n³ and more; see 'Limits' in docs/spec.md)")
    states = random_states(robot, samples, seed)
    checks = _kinematics(robot, states)
    if has_mass(robot):
        checks += _dynamics(robot, states)
    return CheckReport(robot.name, samples, seed, checks)


def _kinematics(robot, states):
    """The kinematic identities of every tip (a tree has several)."""
    frames = robot.numeric("frames")
    orth, jac_fd, moved, jdot_fd = [], [], [], []
    for q, qd, _, _ in states:
        F = np.asarray(frames(q))                       # [T_1, ..., T_n, T_tool] side by side
        for T in np.hsplit(F, F.shape[1] // 4):
            R = T[:3, :3]
            orth.append(max(np.abs(R @ R.T - np.eye(3)).max(), abs(np.linalg.det(R) - 1.0)))
    for tip in ([None] if len(robot.tips) == 1 else robot.tips):
        _tip_kinematics(robot, states, tip, jac_fd, moved, jdot_fd)
    return [
        _check("rotations", "R Rᵀ = I, det R = 1 (every frame)", orth, TOL),
        _check("jacobian_fd", "J q̇ = d/dt FK (central difference)", jac_fd, FD_TOL, f"step {FD_STEP:g}"),
        _check("jacobian_frames", "J_space = Ad(T) J_body, J_base from J_space", moved, TOL),
        _check("jacobian_dot_fd", "J̇ = d/dt J (central difference)", jdot_fd, FD_TOL, f"step {FD_STEP:g}"),
    ]


def _tip_kinematics(robot, states, link, jac_fd, moved, jdot_fd):
    fk = robot.numeric("fk", link=link)
    J = {f: robot.numeric("jacobian", frame=f, link=link) for f in ("base", "space", "body")}
    Jdot = robot.numeric("jacobian_dot", link=link)
    for q, qd, _, _ in states:
        T0 = np.asarray(fk(q))                          # the tool pose
        Tp, Tm = np.asarray(fk(_moved(robot, q, qd, FD_STEP))), np.asarray(fk(_moved(robot, q, qd, -FD_STEP)))
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * FD_STEP)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * FD_STEP) @ T0[:3, :3].T
        Jb = np.asarray(J["base"](q))
        w = [W[2, 1], W[0, 2], W[1, 0]]                # vee of the (skew) Ṙ Rᵀ
        jac_fd.append(_rel(Jb @ qd, np.concatenate([v, w])))
        # J_space = Ad(T) J_body; J_base = [[I, -p^], [0, I]] J_space (velocity of the tool origin)
        Js, Jbody = np.asarray(J["space"](q)), np.asarray(J["body"](q))
        Ad = np.asarray(lie.adjoint(T0), float)
        shift = np.eye(6)
        shift[:3, 3:] = -np.asarray(lie.hat(T0[:3, 3]), float)
        moved.append(max(_rel(Ad @ Jbody, Js), _rel(shift @ Js, Jb)))
        dJ = (np.asarray(J["base"](_moved(robot, q, qd, FD_STEP)))
              - np.asarray(J["base"](_moved(robot, q, qd, -FD_STEP)))) / (2 * FD_STEP)
        jdot_fd.append(_rel(Jdot(q, qd), dJ))


def _dynamics(robot, states):
    robot = robot.open_tree() if robot.constraints else robot     # the tree's identities (closed loops: docs/constraints.md)
    n = robot.nv
    fM, fC, fg = robot.function("M"), robot.function("C"), robot.function("g")
    q, qd, qdd = ca.SX.sym("q", robot.nq), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    Mq = fM(q)
    qdot = _rate(robot, q, qd)                       # d/dt q along the velocity qd
    skew = ca.Function("N", [q, qd], [ca.reshape(ca.jtimes(ca.vec(Mq), q, qdot), n, n) - 2 * fC(q, qd)])
    E = robot.function("kinetic_energy")(q, qd) + robot.function("potential_energy")(q)
    dE = ca.Function("dE", [q, qd, qdd], [ca.jtimes(E, q, qdot) + ca.jtimes(E, qd, qdd)])
    tau_rigid = robot.numeric("tau", friction=False)
    tau_full, qdd_full = robot.numeric("tau"), robot.numeric("qdd")
    qdd_rigid = robot.numeric("qdd", friction=False)
    lagrange = n <= MAX_LAGRANGE_CHECK_JOINTS and not robot.multi_dof   # its graph grows as n^4 (symkin.limits)
    tau_lagrange = robot.numeric("tau", friction=False, method="lagrange") if lagrange else None
    sym, ratio, sk, cqd, energy, inv, lag = [], [], [], [], [], [], []
    weakest = None
    for qv, qdv, qddv, tauv in states:
        M = np.array(fM(qv))
        scale = max(1.0, np.abs(M).max())
        sym.append(np.abs(M - M.T).max() / scale)
        ev, vecs = np.linalg.eigh((M + M.T) / 2)
        ratio.append(ev[0] / max(ev[-1], 1e-300))
        if ratio[-1] <= min(ratio):
            weakest = np.abs(vecs[:, 0])            # the direction M hardly resists, at the worst state
        S = np.array(skew(qv, qdv))
        sk.append(np.abs(S + S.T).max() / max(1.0, np.abs(S).max()))
        cqd.append(_rel(np.array(fC(qv, qdv)) @ qdv, tau_rigid(qv, qdv, np.zeros(n)) - np.array(fg(qv)).ravel()))
        acc = qdd_rigid(qv, qdv, tauv)
        power = float(qdv @ tauv)
        energy.append(abs(float(dE(qv, qdv, acc)) - power) / max(1.0, abs(power)))
        inv.append(_rel(tau_full(qv, qdv, qdd_full(qv, qdv, tauv)), tauv))
        if lagrange:
            lag.append(_rel(tau_lagrange(qv, qdv, qddv), tau_rigid(qv, qdv, qddv)))
    margin = float(np.min(ratio))
    hint = ""
    if not margin > PD_TOL and weakest is not None and np.all(np.isfinite(weakest)):
        owner = [j.name for j in robot.coordinates for _ in range(j.nv)]      # velocity entry -> joint
        names = list(dict.fromkeys(owner[i] for i in np.flatnonzero(weakest >= 0.5 * weakest.max())))
        hint = (f"M is singular or indefinite along joint{'s' if len(names) > 1 else ''} {', '.join(names)}: "
                f"{'they move' if len(names) > 1 else 'it moves'} no mass or inertia (a massless link, or "
                f"a link whose inertia is zero about the joint axis)?")
    if not margin > PD_TOL and not hint:
        hint = "M is singular or indefinite: a joint that moves no mass or inertia?"
    spd = Check("M positive definite (λ_min / λ_max)", bool(margin > PD_TOL), margin, PD_TOL, ">", hint,
                id="mass_positive_definite")
    el_name = "Euler–Lagrange τ = Newton–Euler τ"
    if lagrange:
        el = _check("lagrange_newton_euler", el_name, lag, TOL)
    else:
        why = "multi-DoF joints (Lagrange differentiates in q)" if robot.multi_dof else \
            f"more than {MAX_LAGRANGE_CHECK_JOINTS} joints"
        el = Check(el_name, True, 0.0, TOL, "<=", f"skipped: {why}", id="lagrange_newton_euler", skipped=True)
    return [
        _check("mass_symmetric", "M = Mᵀ", sym, TOL),
        spd,
        _check("mdot_2c_skew", "Ṁ − 2C skew-symmetric", sk, TOL),
        _check("coriolis_velocity", "C q̇ = τ(q, q̇, 0) − g", cqd, TOL),
        _check("energy_balance", "d/dt (K + P) = q̇ᵀ τ (no friction)", energy, TOL),
        _check("forward_inverse_dynamics", "τ(q, q̇, FD(q, q̇, τ)) = τ", inv, TOL),
        el,
    ]
