"""The compiled loop of multi-target (whole-body) IK: ``symkin.ik(robot, {frame: target, ...}, fixed=[...])``
with ``backend="auto"`` or ``"c"``.

:func:`render_multi_ik_c` writes one C translation unit from ``templates/ik_multi.c.j2``: CasADi's C of
the frames' task function (:func:`symkin.inverse_kinematics.multi.task_function`) and of the group step
(:func:`symkin.inverse_kinematics.multi_step.advance_function`), both ``static``, and around them
``<prefix>descend``, the whole Levenberg-Marquardt descent of :mod:`symkin.inverse_kinematics.multi`
(the KKT solve for the fixed frames, the joints held at their limits, the step on the configuration's
group) with a dense LU of its own, so that an iteration costs no Python and no BLAS call.
:func:`compiled_multi_ik` builds it once with :func:`symkin.toolchain.build_cached` (cached on disk by
the source's hash, and on the robot) and returns :class:`CompiledMultiIK`, its ctypes wrapper. The
restarts (their random draws and the time budget) stay in Python, so the C and NumPy paths take the
same attempts.
"""
from __future__ import annotations

import ctypes
import re

import casadi as ca
import numpy as np

from .. import toolchain
from ..inverse_kinematics import multi_step
from ..inverse_kinematics.multi import group_indices, task_function

#: -O1 for the CasADi code (long straight-line code: compiled several times faster than at -O3, and
#: running nearly as fast); the template asks GCC for -O3 on the loop (its inner products and LU
#: vectorise): on talos's four frames the build takes 4.6 s instead of 7.4 s, the descent as fast
CFLAGS = ["-O1", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror"]


def _casadi_code(functions):
    """CasADi's C of ``functions`` (static) and each one's work sizes ``{name: {sz_arg: ...}}``."""
    from .c import CODEGEN_OPTIONS
    from .linkage import internal
    cg = ca.CodeGenerator("ik_multi.c", dict(CODEGEN_OPTIONS))
    for f in functions:
        cg.add(f)
    sizes = {f.name(): {k: max(1, int(getattr(f, k)())) for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
             for f in functions}
    return internal(cg.dump()).rstrip() + "\n", sizes


def render_multi_ik_c(robot, targets, fixed, max_step, prefix="symkin_mik_") -> str:
    """The C of the descent for the target frames ``targets`` and the ``fixed`` frames (in that order)."""
    from ..version import __version__
    from .render import environment
    frames = list(targets) + list(fixed)
    task = task_function(robot, frames).function
    x = task.sx_in()
    if len(x) != 1 + len(frames):
        raise RuntimeError("the compiled multi-target IK takes no parameter inputs")
    e, J = task(*x)
    tasks = ca.Function(f"{prefix}tasks_cs", x, [ca.densify(e), ca.densify(J)])
    advance = multi_step.advance_function(robot, max_step, f"{prefix}advance_cs")
    code, sizes = _casadi_code([tasks, advance])
    iq1, iv1 = group_indices(robot)
    ctx = dict(robot_name=robot.name, version=__version__, spec_hash=robot.spec_hash, prefix=prefix,
               frames=frames, nt=len(targets), nfixed=len(fixed), max_step=repr(float(max_step)),
               casadi_code=code, nq=robot.nq, nv=robot.nv, n1=len(iq1),
               iq1=[int(i) for i in iq1], iv1=[int(i) for i in iv1])
    for name, key in ((tasks.name(), "tasks"), (advance.name(), "advance")):
        for k, v in sizes[name].items():
            ctx[f"{key}_{k}"] = v
    return environment().get_template("ik_multi.c.j2").render(**ctx)


class CompiledMultiIK:
    """ctypes wrapper of a compiled ``<prefix>descend`` and ``<prefix>tasks`` (see ``ik_multi.c.j2``):
    buffers made once; :meth:`set_problem` copies the targets, weights and limits in, :meth:`descend`
    and :meth:`tasks` then copy one configuration in per call."""

    def __init__(self, path, prefix, robot, nt, nfixed):
        self.path = str(path)
        lib = ctypes.CDLL(self.path)
        dp, ip = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
        sizes = (ctypes.c_int * 5)()
        getattr(lib, f"{prefix}sizes")(sizes)
        self.nq, self.nv, self.nt6, self.nf, frames = list(sizes)
        if (self.nq, self.nv, self.nt6, self.nf) != (robot.nq, robot.nv, 6 * nt, 6 * nfixed):
            raise RuntimeError(f"{self.path}: built for another problem")
        self._descend = getattr(lib, f"{prefix}descend")
        self._descend.argtypes = [dp, dp, dp, dp, dp, ctypes.c_double, ctypes.c_int, ctypes.c_double, ctypes.c_int,
                                  ctypes.c_double, dp, ip, dp]
        self._descend.restype = ctypes.c_int
        self._tasks = getattr(lib, f"{prefix}tasks")
        self._tasks.argtypes = [dp, dp, dp, dp]
        self._tasks.restype = ctypes.c_int
        ne = self.nt6 + self.nf
        self._q0, self._q, self._score = np.zeros(self.nq), np.zeros(self.nq), np.zeros(2)
        self._T, self._w = np.zeros(16 * frames), np.zeros(max(self.nt6, 1))
        self._lo, self._hi = np.zeros(self.nq), np.zeros(self.nq)
        self._e, self._J = np.zeros(ne), np.zeros(ne * self.nv)
        self._it = ctypes.c_int(0)
        def p(a):                                # the buffers live as long as self
            return a.ctypes.data_as(dp)
        self._args = (p(self._q0), p(self._T), p(self._w), p(self._lo), p(self._hi))
        self._outs = (p(self._q), ctypes.byref(self._it), p(self._score))
        self._targs = (p(self._q0), p(self._T), p(self._e), p(self._J))

    def set_problem(self, goals, w_sqrt, lower, upper):
        """The frames' 4x4 targets (targets then fixed), the task rows' square-root weights, the limits."""
        self._T[:] = np.concatenate([np.asarray(T, float).reshape(-1, order="F") for T in goals])
        self._w[:self.nt6] = w_sqrt
        self._lo[:] = lower
        self._hi[:] = upper

    def descend(self, q0, tolerance, max_iterations, damping, check_every=0, stall_ratio=1.0):
        """``(status, q, iterations, (fixed error, target error))``; status 0, or < 0: a singular step."""
        self._q0[:] = q0
        status = self._descend(*self._args, float(tolerance), int(max_iterations), float(damping), int(check_every),
                               float(stall_ratio), *self._outs)
        return status, self._q.copy(), self._it.value, (float(self._score[0]), float(self._score[1]))

    def tasks(self, q):
        """``(e, J)`` at ``q``: the stacked errors and base Jacobians (copies)."""
        self._q0[:] = q
        self._tasks(*self._targs)
        return self._e.copy(), self._J.reshape((self.nt6 + self.nf, self.nv), order="F").copy()


def compiled_multi_ik(robot, targets, fixed, max_step) -> CompiledMultiIK:
    """Compile (once: cached on disk by the source's hash, and on the robot) and load the descent."""
    key = ("ik", "multi_c", tuple(targets), tuple(fixed), float(max_step))

    def compute():
        if toolchain.find_compiler() is None:
            raise RuntimeError("backend 'c' needs a C compiler (cc, gcc or clang on PATH, or $CC)")
        prefix = "symkin_mik_"
        source = render_multi_ik_c(robot, targets, fixed, max_step, prefix)
        tag = re.sub(r"\W", "_", f"ik_multi_{robot.name}")[:60]
        lib = toolchain.build_cached(source, tag, CFLAGS)
        return CompiledMultiIK(lib, prefix, robot, len(targets), len(fixed))
    return robot.memo.get(key, compute)
