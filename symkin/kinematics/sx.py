"""The CasADi SX inputs of one robot's functions, its chain in SX, and the Function they make.

What every CasADi builder (``@builder`` in :mod:`symkin.quantities`) shares: the builders in
:mod:`symkin.kinematics.builders`, :mod:`symkin.dynamics.builders`, ... get ``(robot, chain, s)``
from :func:`symkin.functions.function` and return :func:`make`'s Function.
"""
from __future__ import annotations

import casadi as ca

from ..engines import CASADI
from .chain import compile_chain


class Symbols:
    """The SX inputs of one robot's functions."""

    def __init__(self, robot):
        n = robot.n
        self.q = ca.SX.sym("q", robot.nq)      # configurations: nq entries (a free-flyer 7 for 6 DoF)
        self.q1 = ca.SX.sym("q1", robot.nq)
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

    def compute():
        s = Symbols(robot)
        return (compile_chain(robot, CASADI, s.param_map), s)
    return robot.memo.get(key, compute)


def make(name, robot, s, in_names, out, out_name):
    names, args = s.inputs(*in_names)
    return ca.Function(f"{robot.name}_{name}", args, [out], names, [out_name])
