""":class:`Robot`: the robot model of :mod:`symkin.model` with its methods -- every quantity
symbolically (SymPy) and as CasADi ``Function`` s, plus numeric evaluation.

Symbolic results keep *all* spec parameters as symbols (``a1``, ``m2``, ...), which is what a
textbook prints; pass ``numeric=True`` to substitute the values the spec gives.
"""
from __future__ import annotations

import copy
import dataclasses

import numpy as np
import sympy as sp

from . import floating, functions
from . import kinematics as kin
from .dynamics import builders as dynamics
from .dynamics import derivative_builders as dynamics_derivatives
from .engines import SYMPY
from .identification.methods import IdentificationMethods
from .constraints.methods import ConstraintMethods
from .model import RobotModel
from .sympy_helpers import tidy
from .physical import check_physical
from .symbols import parameter_by_name, parameter_value, robot_symbols


class Robot(RobotModel, IdentificationMethods, ConstraintMethods):
    """A robot (:class:`~symkin.model.RobotModel`) and everything symkin computes of it."""

    # ------------------------------------------------------------------ symbols
    @property
    def q(self) -> sp.Matrix:
        """Joint variables as a SymPy column, named after the joints."""
        return self._symbols("q")

    @property
    def qd(self) -> sp.Matrix:
        return self._symbols("qd")

    @property
    def qdd(self) -> sp.Matrix:
        return self._symbols("qdd")

    def _symbols(self, kind):
        """The joint symbols of one role (:mod:`symkin.symbols`: distinct by construction, whatever the names)."""

        def compute():
            params = [s.name for s in self.parameters]
            if not self.multi_dof:
                return robot_symbols(self.joint_names, params)
            from .joints import Q_LABELS, V_LABELS     # q: nq entries (x, y, z, qx, ... of a free-flyer), the rates nv
            qn = [n for j in self.coordinates for n in
                  ([f"{j.name}_{lb}" for lb in Q_LABELS[j.type]] if j.multi_dof else [j.name])]
            vn = [n for j in self.coordinates for n in
                  ([f"{j.name}_{lb}" for lb in V_LABELS[j.type]] if j.multi_dof else [j.name])]
            a, b = robot_symbols(qn, params), robot_symbols(vn, params + qn)
            return {k: (a[k] if k == "q" else b[k]) for k in a}
        return sp.Matrix(self.memo.get(("symbols",), compute)[kind])

    def symbol(self, name) -> sp.Symbol:
        """The SymPy symbol of the parameter ``name`` (a string): ``robot.symbol("a1")``.

        Parameters are :class:`symkin.symbols.RobotSymbol` s, so ``sympy.Symbol("a1")`` is not one of
        them; use this (or :attr:`symbols`) to build expressions and substitutions."""
        return parameter_by_name(self, name)

    @property
    def symbols(self) -> dict:
        """``{name: symbol}`` of every parameter, in spec order."""
        return {s.name: s for s in self.parameters}

    def chain(self, numeric=False):
        """The robot's constants as SymPy (``numeric=True`` substitutes parameter values)."""
        return self.memo.get(("kinematics", "chain_sympy", bool(numeric)),
                          lambda: kin.compile_chain(self, SYMPY, numeric=numeric))


    def with_parameters(self, values: dict) -> "Robot":
        """A copy with parameter values set or changed: ``{'m1': 2.0}`` or ``{robot.symbol('m1'): 2.0}``.

        Values are finite real numbers, or ``None`` to make a parameter symbolic again. The copy is
        checked as a loaded robot is (:func:`symkin.physical.check_physical`: ``m1 = -2`` for a mass is
        a ``SpecError``); an unknown name, or a SymPy symbol that is not the robot's, is a ``KeyError``.
        """
        new = copy.copy(self)
        params = dict(self.parameters)
        shown = {}
        for key, v in values.items():
            sym = parameter_by_name(self, key)
            params[sym] = parameter_value(v, sym.name)
            shown[sym.name] = params[sym]
        new.parameters = params
        new.source = self.source + "".join(f"\n# param {k}={v}" for k, v in sorted(shown.items()))
        return check_physical(new, changed={parameter_by_name(self, k) for k in values})

    def without_friction(self) -> "Robot":
        """A copy whose joints have no viscous or Coulomb friction (the rigid-body dynamics alone)."""
        new = copy.copy(self)
        new.joints = [dataclasses.replace(j, viscous=sp.Integer(0), coulomb=sp.Integer(0), coulomb_negative=None,
                                          friction_offset=sp.Integer(0)) for j in self.joints]
        new.source = self.source + "\n# friction removed"
        return new

    # ------------------------------------------------------------------ display
    def _summary(self):
        from .report.derivation import summary
        return summary(self)

    def __repr__(self) -> str:
        """A short summary: name, joints, convention and the joint table (not the dataclass's fields)."""
        return self._summary().text().rstrip("\n")

    def _repr_markdown_(self):
        return self._summary().markdown()

    def _repr_latex_(self):
        return self._summary().latex(standalone=False)

    def with_symbolic_inertia(self) -> "Robot":
        """A copy whose links' masses, centres of mass and inertias are symbols ``m1``, ``cx1``, ``Ixx1``, ...
        valued as the spec (:mod:`symkin.dynamics.symbolic_inertia`)."""
        from .dynamics.symbolic_inertia import with_symbolic_inertia
        return with_symbolic_inertia(self)

    @property
    def has_friction(self) -> bool:
        return any(j.has_friction for j in self.coordinates)

    def kinematic_symbols(self) -> set:
        """Parameters that the kinematics (FK, Jacobians) depend on."""
        out = set()
        for m in [self.base] + [lk.offset for lk in self.links] + \
                [x for j in self.joints for x in (j.pre, j.post, j.twist)]:
            out |= m.free_symbols
        return out

    # ------------------------------------------------------- configuration space
    # q has nq entries, v (= qd) nv: a free-flyer is [x, y, z, qx, qy, qz, qw] / [v; w] in the body
    # frame, as Pinocchio (symkin.joints, docs/conventions.md); nq = nv = n without multi-DoF joints.

    def neutral(self) -> np.ndarray:
        """The neutral configuration (nq entries): joints at 0, quaternions at the identity."""
        return floating.neutral(self)

    def random_configuration(self, seed=None, box: float = 1.0) -> np.ndarray:
        """A random configuration (``seed``: an int or a ``numpy.random.Generator``): joints within their
        limits, base positions in ``[-box, box]``, rotations uniform."""
        return floating.random_configuration(self, seed, box)

    def integrate(self, q, v) -> np.ndarray:
        """``q (+) v``: the configuration reached from ``q`` with the constant velocity ``v`` in unit time."""
        return np.array(floating.integrate(self, floating.check_q(self, q), floating.check_v(self, v)), dtype=float)

    def difference(self, q0, q1) -> np.ndarray:
        """``q1 (-) q0``: the velocity ``v`` (nv entries) with ``integrate(q0, v) = q1``."""
        return np.array(floating.difference(self, floating.check_q(self, q0, "q0"), floating.check_q(self, q1, "q1")),
                        dtype=float)

    # -------------------------------------------------------------- kinematics
    def _tidied(self, key, compute, simplify):
        """``compute()`` memoised under ``key``; with ``simplify`` its cheap tidy (expand + trigsimp
        of entries small enough, :func:`symkin.sympy_helpers.tidy`), memoised too."""
        raw = self.memo.get(key, compute)
        if not simplify:
            return raw
        return self.memo.get(key + ("tidy",), lambda: tidy(raw))

    def link_transforms(self, numeric=False, simplify=False):
        """The constant-plus-joint transforms ``A_i = T_{parent(i)}^{i}(q)`` (DH's A matrices), SymPy:
        from the link frame of joint i's parent (or the base frame 0) to link frame i."""
        def run():
            c = self.chain(numeric)
            qb = c.body_values(self.q)
            return [c.pre[i] * kin.joint_motion(c, i, qb[i]) * c.post[i] for i in range(c.nb)]
        return self._tidied(("kinematics", "A", numeric), run, simplify)

    def frames(self, numeric=False, simplify=False):
        """``T_world_i`` of every moving link's frame, then the tool (the first tip), SymPy 4x4 each."""

        def run():
            _, lf, T = kin.frames(self.chain(numeric), self.q, self.tips[0])
            return list(lf) + [T]
        return self._tidied(("kinematics", "frames", numeric), run, simplify)

    def forward_kinematics(self, numeric=False, simplify=False, link=None) -> sp.Matrix:
        """``T_world_link(q)``, SymPy 4x4, of the tool (``link=None``: the single tip) or any named frame
        (``robot.link_names``); ``simplify=True``: the textbook form ``derive`` prints, ``a1*cos(q1) +
        a2*cos(q1 + q2)`` (:meth:`printed_form`)."""
        name = self.link(link).name
        key = ("kinematics", "fk", name, numeric)
        raw = self.memo.get(key, lambda: kin.forward_kinematics(self.chain(numeric), self.q, name))
        if not simplify:
            return raw
        return self.memo.get(key + ("printed",), lambda: self.printed_form(raw, numeric))

    def printed_form(self, M, numeric=False) -> sp.Matrix:
        """``M`` through ``symkin derive``'s printing pipeline (:mod:`symkin.printing.pipeline`):
        expanded in the joint angles (and the absolute angles of parallel joints: ``cos(q1 + q2)``),
        reduced modulo ``c² + s² = 1``, float round-off (``2.08e-12*sin(q2)`` of a URDF's origins)
        dropped, collapsed into sums of angles. Bounded by sizes: an entry over the budget is
        returned as computed."""
        from .printing.pipeline import Simplifier
        simplifier = self.memo.get(("kinematics", "printing pipeline", numeric),
                                   lambda: Simplifier(self, numeric=numeric))
        return sp.Matrix(M).applyfunc(lambda e: simplifier.simplify(e).value)

    fk = forward_kinematics

    def screw_axes(self, form="space", numeric=False, link=None):
        """``(M, [S_i])`` space-form or ``(M, [B_i])`` body-form screw axes at q = 0, SymPy."""
        name = self.link(link).name
        return self.memo.get(("kinematics", "screws", form, numeric, name),
                          lambda: kin.screw_axes(self.chain(numeric), form, name))

    def poe_forward_kinematics(self, form="space", numeric=False, link=None):
        """``T(q)`` as ``e^[S1]q1 ... e^[Sn]qn M`` (space) or ``M e^[B1]q1 ... e^[Bn]qn`` (body)."""
        name = self.link(link).name
        return self.memo.get(("kinematics", "poe_fk", form, numeric, name),
                          lambda: kin.poe_forward_kinematics(self.chain(numeric), self.q, form, name))

    def jacobian(self, frame="base", numeric=False, simplify=False, link=None) -> sp.Matrix:
        """6 x n Jacobian (rows ``[v; w]``) of the tool (or the frame ``link``) in ``base``, ``space`` or
        ``body`` (see docs/conventions.md)."""
        frame = kin.Frame.parse(frame)
        name = self.link(link).name
        return self._tidied(("kinematics", "J", frame, numeric, name),
                            lambda: kin.jacobian(self.chain(numeric), self.q, frame, name), simplify)

    def geometric_jacobian(self, numeric=False, simplify=False, link=None):
        """Spong's geometric Jacobian: the ``base`` frame."""
        return self.jacobian("base", numeric, simplify, link)

    def space_jacobian(self, numeric=False, simplify=False, link=None):
        """``J_s`` of the product of exponentials (Pinocchio ``WORLD``)."""
        return self.jacobian("space", numeric, simplify, link)

    def body_jacobian(self, numeric=False, simplify=False, link=None):
        """``J_b`` in tool axes (Pinocchio ``LOCAL``)."""
        return self.jacobian("body", numeric, simplify, link)

    def analytic_jacobian(self, convention="rpy", numeric=False, link=None):
        """Jacobian of ``[p; Euler angles]`` (``rpy`` or ``zyz`` rates)."""
        name = self.link(link).name
        return self.memo.get(("kinematics", "Ja", convention, numeric, name),
                          lambda: kin.analytic_jacobian(self.chain(numeric), self.q, convention, name))

    def jacobian_derivative(self, frame="base", numeric=False, link=None):
        """``J_dot(q, q_dot)``."""
        name = self.link(link).name
        return self.memo.get(("kinematics", "Jdot", frame, numeric, name), lambda: kin.time_derivative(
            SYMPY, self.jacobian(frame, numeric, link=name), self.q, self.qd))

    def task_rows(self, samples: int = 3, tol: float = 1e-9, limit: bool = True):
        """Rows of the base Jacobian that are not identically zero (the first n of them; all of them
        with ``limit=False``: the directions the tool moves in at all): the task space.

        Found from the CasADi Jacobian at seeded random configurations (and random values of
        free parameters): cheap for any arm, unlike simplifying every symbolic entry. A row
        that vanishes at all samples but not identically would need a measure-zero coincidence.
        """

        def run():
            rng = np.random.default_rng(0)
            f = self.numeric("jacobian")
            nfree = len(self.free_parameters)
            peak = np.zeros(6)
            for _ in range(samples):
                args = [rng.uniform(-2.0, 2.0, self.n)]
                if nfree:
                    args.append(rng.uniform(0.5, 1.5, nfree))
                peak = np.maximum(peak, np.max(np.abs(f(*args)), axis=1))
            return [i for i in range(6) if peak[i] > tol]
        rows = self.memo.get(("kinematics", "task_rows", samples, tol), run)
        return list(rows[: self.n] if limit else rows)

    def jacobian_determinant(self, rows=None, numeric=False):
        """``det J`` of the square task part, factored (2R: ``a1*a2*sin(q2)``)."""
        rows = self.task_rows() if rows is None else rows
        return self.memo.get(("kinematics", "detJ", tuple(rows), numeric),
                          lambda: kin.jacobian_determinant(self.jacobian("base", numeric), rows))

    def singular_configurations(self, numeric=False):
        """``{factor of det J: [{q_i: value}, ...]}``."""
        return kin.singular_configurations(self.jacobian_determinant(numeric=numeric), list(self.q))

    def manipulability(self, numeric=False):
        """Yoshikawa's ``sqrt(det(J J^T))`` of the task Jacobian."""
        Jr = self.jacobian("base", numeric).extract(self.task_rows(), list(range(self.n)))
        return kin.manipulability(SYMPY, Jr)

    def joint_torques(self, wrench, frame="base", numeric=False, link=None):
        """Statics ``tau = J^T F`` for a wrench ``F = [f; m]`` on the tool (or ``link``) in ``frame``."""
        return kin.joint_torques(SYMPY, self.jacobian(frame, numeric, link=link), wrench)

    # ------------------------------------------------------------------ CasADi
    def function(self, quantity, **opts):
        """CasADi ``Function`` of a quantity: ``fk``, ``jacobian`` (``frame=``), ``M``, ``C``, ``g``,
        ``tau``, ``qdd``, ``jacobian_dot``, ``analytic_jacobian``, ``manipulability``, ``frames``."""
        return functions.function(self, quantity, **opts)

    def numeric(self, quantity, deg=False, **opts):
        """The numeric door: a fast NumPy callable of ``quantity`` (``robot.numeric("M")(q)``), NumPy in
        and out, one state or a batch ``(N, n)`` stacked on a leading axis, ~1 µs overhead (preallocated
        CasADi buffers); options as :meth:`function` (``frame=``, ``link=``, ``friction=``), ``deg=True``
        for ``q`` in degrees. :meth:`function` is the CasADi door, :meth:`evaluate` the checked one-shot
        call ``symkin eval`` runs."""
        return functions.numeric(self, quantity, deg=deg, **opts)

    def jax(self, quantity, **opts):
        """The quantity as a JAX function (``robot.jax("tau")(q, qd, qdd)``): the array code of the
        ``--target jax`` export, built in-process; inputs ``(..., n)``, works under ``jax.jit``,
        ``jax.vmap``, ``jax.grad``/``jacfwd`` (docs/codegen.md#jax-and-pytorch). Needs ``symkin[jax]``."""
        from .codegen.learning import array_function
        return array_function(self, "jax", quantity, **opts)

    def torch(self, quantity, **opts):
        """The quantity as a PyTorch function (``robot.torch("qdd")(q, qd, tau)``): the array code of the
        ``--target torch`` export, built in-process; autograd, ``torch.compile``, ``torch.func.vmap``
        (docs/codegen.md#jax-and-pytorch). Needs ``symkin[torch]``."""
        from .codegen.learning import array_function
        return array_function(self, "torch", quantity, **opts)

    def evaluate(self, quantity, q, qd=None, qdd=None, tau=None, frame="base", point=None,
                 params=None, friction=True, wrench=None, link=None, deg=False):
        """What ``symkin eval`` prints: one quantity at one state, every input checked (lengths,
        finiteness, unit quaternions, parameters without a value) with an error message for the user,
        plus the CLI's extras (``point=``, ``params=``); see :func:`symkin.functions.evaluate`. It calls
        :meth:`numeric` (use that in loops: no checks, no lookups). ``deg=True``: the revolute entries
        of ``q`` are degrees (:mod:`symkin.units`)."""
        if deg:
            from .units import to_radians
            q = to_radians(self, q)
        return functions.evaluate(self, quantity, q, qd=qd, qdd=qdd, tau=tau, frame=frame, point=point,
                                  params=params, friction=friction, wrench=wrench, link=link)


    # ---------------------------------------------------------------- dynamics
    # M(q) qdd + C(q, qd) qd + g(q) + friction(qd) = tau (docs/conventions.md), symbolic (SymPy).
    # method="rnea" (default): the recursive algorithms of symkin.dynamics.recursive run in SymPy (compact
    # expressions, seconds for 6-DoF arms); method="lagrange": the Euler-Lagrange derivation of
    # symkin.dynamics.lagrange (link COM Jacobians, C from the Christoffel symbols of M), textbook style.
    # Both are exact and equal; neither simplifies unless simplify=True (cheap expand/trigsimp).

    @property
    def tau_symbols(self) -> sp.Matrix:
        """Joint torque symbols ``tau_<joint>`` (inputs of :meth:`forward_dynamics`)."""
        return self._symbols("tau")

    def _dyn(self, what, numeric, method, simplify):
        key = ("dynamics", what, bool(numeric), dynamics.Method.parse(method).value, bool(simplify))

        def compute():
            value = dynamics.symbolic(self, what, numeric=numeric, method=method)
            return tidy(value) if simplify else value
        return self.memo.get(key, compute)

    def mass_matrix(self, numeric=False, method="rnea", simplify=False) -> sp.Matrix:
        """``M(q)``, n x n, with the reflected motor inertia ``r^2 Jm`` on the diagonal."""
        return self._dyn("M", numeric, method, simplify)

    def christoffel_symbols(self, numeric=False, method="lagrange", simplify=False):
        """``c[i][j][k] = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2`` (nested lists, symmetric in j, k).

        By default from the derivatives of the link Jacobians (``method="lagrange"``, the faster
        here); ``method="rnea"`` reads them off the recursive ``C(q, e_k)``."""
        return self._dyn("christoffel", numeric, method, simplify)

    def coriolis_matrix(self, numeric=False, method="rnea", simplify=False) -> sp.Matrix:
        """``C(q, qd)`` with ``C_ij = sum_k c[i][j][k] qd_k``, so ``Mdot - 2C`` is skew-symmetric."""
        return self._dyn("C", numeric, method, simplify)

    def gravity_vector(self, numeric=False, method="rnea", simplify=False) -> sp.Matrix:
        """``g(q) = dP/dq`` (n x 1), gravity ``robot.gravity`` in world coordinates."""
        return self._dyn("g", numeric, method, simplify)

    def friction_torque(self, numeric=False) -> sp.Matrix:
        """``viscous_i qd_i + coulomb_i sign(qd_i)`` (n x 1)."""
        return self._dyn("friction", numeric, "lagrange", False)

    def kinetic_energy(self, numeric=False, method="rnea", simplify=False):
        """``K = qd^T M(q) qd / 2`` (motor inertia included)."""
        return self._dyn("K", numeric, method, simplify)

    def potential_energy(self, numeric=False, simplify=False):
        """``P(q) = -sum_i m_i g^T p_ci``."""
        return self._dyn("P", numeric, "lagrange", simplify)

    def inverse_dynamics(self, friction=True, numeric=False, method="rnea", simplify=False) -> sp.Matrix:
        """``tau = M qdd + C qd + g (+ friction)`` in ``robot.q``, ``robot.qd``, ``robot.qdd``."""
        return self._dyn("tau" if friction else "tau_rigid", numeric, method, simplify)

    def inverse_dynamics_derivatives(self, friction=True, numeric=False):
        """``(dtau/dq, dtau/dqd, dtau/dqdd = M)`` (SymPy, n x n each) by the analytical recursion of
        Carpentier & Mansard; exact and unsimplified (small arms). CasADi: ``function("rnea_derivatives")``."""
        key = ("dynamics", "rnea_derivatives", bool(friction), bool(numeric))
        return self.memo.get(key, lambda: dynamics_derivatives.symbolic(self, "rnea", friction=friction,
                                                                        numeric=numeric))

    def inverse_mass_matrix(self, numeric=False) -> sp.Matrix:
        """``M^-1(q)`` (SymPy) by the articulated-body recursion, without inverting ``M`` (small arms).
        CasADi: ``function("Minv")``."""
        key = ("dynamics", "Minv", bool(numeric))
        return self.memo.get(key, lambda: dynamics_derivatives.symbolic(self, "Minv", numeric=numeric))

    def forward_dynamics(self, friction=True, numeric=False, method="rnea"):
        """``qdd = M^-1 (tau - C qd - g - friction)`` in ``robot.tau_symbols``, by a symbolic LU solve
        of ``M`` (``method="rnea"`` or ``"lagrange"``) or by the articulated-body algorithm
        (``method="aba"``, no solve). Fine for small arms; for more joints use ``robot.function("qdd")``.
        """
        return self._dyn("qdd" if friction else "qdd_rigid", numeric, method, False)
