"""The CasADi functions of multi-target IK (:mod:`symkin.inverse_kinematics.multi`), built once per
robot and set of frames and cached on the robot:

* ``tasks(q, T_1..T_k) -> (e, J)``: the frames' 6-row errors and ``base`` Jacobians
  (:func:`~symkin.inverse_kinematics.multi.task_function`);
* ``advance(q, dv, lower, upper) -> q_next``: the step capped at ``max_step`` per entry, integrated on
  the configuration's group (``integrate(q, dv)``, quaternions renormalised) and clamped to the limits.

Code generation compiles both into the C descent (:mod:`symkin.codegen.ik_multi`); here they run on
CasADi's virtual machine for the NumPy loop (:class:`~symkin.inverse_kinematics.multi.NumpyDescent`,
``backend="casadi"`` or no C compiler), called through preallocated NumPy buffers (no DM conversion).
"""
from __future__ import annotations

import re

import casadi as ca
import numpy as np

from .. import joints
from ..engines import CASADI


def advance_function(robot, max_step, name):
    """``advance(q, dv, lower, upper) -> q_next`` (SX; see the module docstring)."""
    nq, nv = robot.nq, robot.nv
    q, dv = ca.SX.sym("q", nq), ca.SX.sym("dv", nv)
    lo, hi = ca.SX.sym("lower", nq), ca.SX.sym("upper", nq)
    big = ca.mmax(ca.fabs(dv))
    step = dv * ca.fmin(1.0, max_step / ca.fmax(big, 1e-300))
    out = ca.fmin(ca.fmax(ca.vertcat(*_integrate(robot, q, step)), lo), hi)
    return ca.Function(name, [q, dv, lo, hi], [out], ["q", "dv", "lower", "upper"], ["q_next"])


def _integrate(robot, q, dv):
    """``integrate(q, dv)`` in SX with each quaternion (or ``cos, sin`` pair) renormalised."""
    out, iq, iv = [], 0, 0
    for j in robot.coordinates:
        if j.multi_dof:
            seg = joints.integrate(CASADI, j.type, [q[iq + k] for k in range(j.nq)], [dv[iv + k] for k in range(j.nv)])
            for a, b in joints.unit_parts(j.type):
                norm = ca.sqrt(sum((seg[k] * seg[k] for k in range(a + 1, b)), seg[a] * seg[a]))
                seg[a:b] = [seg[k] / norm for k in range(a, b)]
            out.extend(seg)
        else:
            out.append(q[iq] + dv[iv])
        iq, iv = iq + j.nq, iv + j.nv
    return out


class Buffered:
    """A CasADi Function called through preallocated buffers: ``f(*arrays)`` writes the inputs in
    place, runs, and returns the output arrays (views, overwritten by the next call)."""

    def __init__(self, f):
        self.f = f
        self._buf, self._run = f.buffer()
        self.ins = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self.outs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self.ins):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self.outs):
            self._buf.set_res(i, memoryview(a))
        self.shapes = [(f.size1_out(i), f.size2_out(i)) for i in range(f.n_out())]
        if any(not f.sparsity_out(i).is_dense() for i in range(f.n_out())):
            raise ValueError(f"{f.name()}: dense outputs expected")

    def set(self, i, x):
        self.ins[i][:] = np.asarray(x, float).reshape(-1, order="F")

    def run(self):
        self._run()
        return [o.reshape(s, order="F") if s[1] > 1 else o for o, s in zip(self.outs, self.shapes)]


class MultiIKFunctions:
    """``tasks`` and ``advance`` (:class:`Buffered`) on CasADi's virtual machine."""

    def __init__(self, robot, task, max_step):
        tag = re.sub(r"\W", "_", f"{robot.name}_{task.name()}")
        x = task.sx_in()
        e, J = task(*x)
        tasks = ca.Function(f"{tag}_dense", x, [ca.densify(e), ca.densify(J)])
        advance = advance_function(robot, max_step, f"{tag}_advance")
        self.tasks, self.advance = Buffered(tasks), Buffered(advance)


def functions(robot, frames, max_step):
    """The :class:`MultiIKFunctions` of ``robot`` for ``frames`` (cached on the robot)."""
    from .multi import task_function
    key = ("ik", "multi_functions", tuple(frames), float(max_step))
    return robot.memo.get(key, lambda: MultiIKFunctions(robot, task_function(robot, frames).function, max_step))
