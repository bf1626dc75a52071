"""CasADi ``Function`` s of a robot, by quantity name.

Every function takes ``q`` first, then (as the quantity needs) ``qd``, ``qdd`` / ``tau``,
and, when the robot has parameters without a value, a last input ``p`` with those
parameters in spec order (``robot.free_parameters``).

Builders are registered by name in :data:`BUILDERS`; kinematics lives here, the
dynamics module registers its own. Functions are cached on the robot.
"""
from __future__ import annotations

import re

import casadi as ca

from . import kinematics as kin
from .engines import CASADI

BUILDERS = {}
# quantities whose value is a vector (1-D in NumPy) or a scalar; all others are matrices
VECTOR_QUANTITIES = {"g", "tau", "qdd", "statics", "friction", "jacobian_determinant", "manipulability",
                     "kinetic_energy", "potential_energy"}


def builder(name):
    def deco(fn):
        BUILDERS[name] = fn
        return fn
    return deco


class Symbols:
    """The SX inputs of one robot's functions."""

    def __init__(self, robot):
        n = robot.n
        self.q = ca.SX.sym("q", n)
        self.qd = ca.SX.sym("qd", n)
        self.qdd = ca.SX.sym("qdd", n)
        self.tau = ca.SX.sym("tau", n)
        free = robot.free_parameters
        self.p = ca.SX.sym("p", len(free))
        self.param_map = {s: self.p[i] for i, s in enumerate(free)}
        self.has_p = bool(free)

    def inputs(self, *names):
        args = [getattr(self, k) for k in names]
        if self.has_p:
            names = names + ("p",)
            args.append(self.p)
        return list(names), args


def chain_sx(robot):
    """The robot's chain in CasADi SX and its input symbols (cached)."""
    key = ("functions", "chain_sx")
    if key not in robot.memo:
        s = Symbols(robot)
        robot.memo[key] = (kin.compile_chain(robot, CASADI, s.param_map), s)
    return robot.memo[key]


def function(robot, quantity: str, **opts) -> ca.Function:
    """The CasADi Function of ``quantity`` (``fk``, ``jacobian``, ``M``, ``C``, ``g``, ``tau``, ``qdd``, ...)."""
    if quantity not in BUILDERS:
        raise ValueError(f"unknown quantity {quantity!r}; pick one of {', '.join(sorted(BUILDERS))}")
    if opts.get("link", 0) is None:
        del opts["link"]                      # the default: the single tip
    elif "link" in opts:
        opts["link"] = robot.link(opts["link"]).name
        if robot.tips == [opts["link"]]:
            del opts["link"]
    key = ("functions", quantity, tuple(sorted(opts.items())))
    if key not in robot.memo:
        chain, s = chain_sx(robot)
        robot.memo[key] = BUILDERS[quantity](robot, chain, s, **opts)
    return robot.memo[key]


def make(name, robot, s, in_names, out, out_name):
    names, args = s.inputs(*in_names)
    return ca.Function(f"{robot.name}_{name}", args, [out], names, [out_name])


def link_suffix(robot, link) -> str:
    """``""`` for the tool of a single-tip robot, else ``"_<link>"`` (as an identifier): function names
    ``NAME_fk``, ``NAME_fk_<link>``."""
    if link is None or robot.tips == [link]:
        return ""
    return "_" + re.sub(r"\W", "_", link)


@builder("fk")
def _fk(robot, chain, s, link=None):
    out_name = "T_world_tool" if link is None or robot.tips == [link] else "T_world_link"
    return make("fk" + link_suffix(robot, link), robot, s, ("q",), kin.forward_kinematics(chain, s.q, link), out_name)


@builder("frames")
def _frames(robot, chain, s):
    """Every moving link's frame, then the tool, stacked: a 4 x 4(n+1) matrix [T_world_1, ..., T_world_tool]."""
    _, lf, T = kin.frames(chain, s.q, robot.tips[0])
    return make("frames", robot, s, ("q",), ca.horzcat(*lf, T), "T_world_links")


@builder("jacobian")
def _jacobian(robot, chain, s, frame="base", link=None):
    frame = kin.Frame.parse(frame)
    return make(f"jacobian_{frame.value}" + link_suffix(robot, link), robot, s, ("q",),
                kin.jacobian(chain, s.q, frame, link), f"J_{frame.value}")


@builder("jacobian_dot")
def _jacobian_dot(robot, chain, s, frame="base", link=None):
    frame = kin.Frame.parse(frame)
    out = kin.jacobian_derivative(chain, s.q, s.qd, frame, link)
    return make(f"jacobian_dot_{frame.value}" + link_suffix(robot, link), robot, s, ("q", "qd"), out,
                f"Jdot_{frame.value}")


@builder("analytic_jacobian")
def _analytic(robot, chain, s, convention="rpy", link=None):
    out = kin.analytic_jacobian(chain, s.q, convention, link)
    return make(f"analytic_jacobian_{convention}" + link_suffix(robot, link), robot, s, ("q",), out, "J_a")


@builder("manipulability")
def _manip(robot, chain, s):
    J = kin.jacobian(chain, s.q, kin.Frame.BASE)
    rows = robot.task_rows()
    Jr = J[rows, :]
    return make("manipulability", robot, s, ("q",), ca.sqrt(ca.fmax(ca.det(Jr @ Jr.T), 0)), "w")


class NumericFunction:
    """A CasADi Function called through a preallocated buffer: NumPy in, NumPy out, ~1 µs overhead.

    ``fn(q, ...)`` returns a fresh array: 2-D for matrix quantities (fk, jacobian, M, C, ...,
    even when a dimension is 1), 1-D for vector quantities (g, tau, qdd, statics), a float for
    scalars. Not re-entrant: one call at a time per object.
    """

    def __init__(self, f: ca.Function, matrix: bool = True):
        import numpy as np
        self.function = f
        self.matrix = matrix
        self._buf, self._eval = f.buffer()
        self._args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self._sizes = [f.size1_in(i) * f.size2_in(i) for i in range(f.n_in())]
        if any(f.nnz_in(i) != self._sizes[i] for i in range(f.n_in())):
            raise ValueError(f"{f.name()}: sparse inputs are not supported")
        for i, a in enumerate(self._args):
            self._buf.set_arg(i, memoryview(a))
        self._outs = []
        for i in range(f.n_out()):
            dense = f.sparsity_out(i).is_dense()
            out = np.zeros(f.nnz_out(i))
            self._outs.append((out, dense, f.sparsity_out(i), (f.size1_out(i), f.size2_out(i))))
            self._buf.set_res(i, memoryview(out))

    def __call__(self, *args):
        import numpy as np
        if len(args) != len(self._args):
            raise TypeError(f"{self.function.name()} takes {len(self._args)} arguments, got {len(args)}")
        for a, x, size in zip(self._args, args, self._sizes):
            x = np.asarray(x, dtype=float)
            if x.size != size:
                raise ValueError(f"{self.function.name()}: an input has {x.size} values, expected {size}")
            a[:] = x.reshape(-1, order="F")
        self._eval()
        results = []
        for out, dense, sp_, (r, c) in self._outs:
            if dense:
                m = out.reshape((r, c), order="F").copy()
            else:
                m = np.array(ca.DM(sp_, out).full())
            if not self.matrix:
                m = m.reshape(-1)
                m = float(m[0]) if m.size == 1 else m
            results.append(m)
        return results[0] if len(results) == 1 else tuple(results)


def numeric(robot, quantity: str, **opts) -> NumericFunction:
    """The fast NumPy callable of ``robot.function(quantity, **opts)`` (cached)."""
    if opts.get("link", 0) is None:
        del opts["link"]
    key = ("numeric", quantity, tuple(sorted(opts.items())))
    if key not in robot.memo:
        robot.memo[key] = NumericFunction(function(robot, quantity, **opts),
                                            matrix=quantity not in VECTOR_QUANTITIES)
    return robot.memo[key]


@builder("jacobian_determinant")
def _det(robot, chain, s):
    """``det`` of the square task part of the base Jacobian (rows ``robot.task_rows()``)."""
    J = kin.jacobian(chain, s.q, kin.Frame.BASE)
    rows = robot.task_rows()
    if len(rows) != robot.n:
        raise ValueError(f"the task Jacobian of {robot.name} is {len(rows)}x{robot.n}, not square; "
                         f"use manipulability")
    return make("jacobian_determinant", robot, s, ("q",), ca.det(J[rows, :]), "det_J")


@builder("statics")
def _statics(robot, chain, s, frame="base", link=None):
    """``tau = J^T F``: joint torques balancing a wrench ``F = [f; m]`` on the tool (or ``link``) in ``frame``."""
    frame = kin.Frame.parse(frame)
    F = ca.SX.sym("F", 6)
    J = kin.jacobian(chain, s.q, frame, link)
    names, args = s.inputs("q")
    names.insert(1, "F")
    args.insert(1, F)
    return ca.Function(f"{robot.name}_statics_{frame.value}" + link_suffix(robot, link), args, [J.T @ F],
                       names, ["tau"])
