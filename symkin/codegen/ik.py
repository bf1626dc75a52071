"""Exported inverse kinematics: C that solves IK with no Python, and its Python wrapper.

:func:`render_ik_c` gives three texts for ``symkin export ROBOT --functions ...,ik``:

* ``c``  -- a complete C translation unit (write it as e.g. ``NAME_ik.c`` and compile it with
  the rest; it depends on nothing but libm): CasADi's code of one damped-least-squares step
  (:func:`symkin.inverse_kinematics.compiled.step_function`, named ``<prefix>ik_step``) and ``<prefix>ik``, the loop
  with stall detection and random restarts around it;
* ``h``  -- the declarations, documented (``T_target`` is 4x4 row-major, like ``<prefix>fk``'s output);
* ``py`` -- Python to append to the generated NumPy-only module: ``ik(T_target, q0=None, ...)``
  returning ``(q, success, error)`` with ``error = (position [m], rotation [rad])``. It calls the
  C through ctypes when the shared library is next to the module, else runs the same iteration
  in NumPy on the module's own ``fk`` and ``jacobian(q, frame="body")``.

:func:`compiled_ik` builds that C into a shared library in a cache directory and returns a
ctypes-backed solver; :func:`symkin.inverse_kinematics.solver.solve` uses it for ``backend="c"``.
"""
from __future__ import annotations

import copy
import ctypes
import math

import numpy as np

from ..inverse_kinematics import compiled as ik_fast
from .. import toolchain
from .catalog import fragment

#: extra steps after convergence, kept while the error still falls
POLISH = 2
#: the compiled loop checks for a stalled attempt every C_CHECK_EVERY steps (an attempt whose error
#: did not fall below STALL_RATIO of the last check's is abandoned). 5 rather than the CasADi
#: chunk's 10: a joint held at a limit plateaus within a few steps, and abandoning it sooner cut the
#: near-limit tail by a third (bench/bench_ik.py --targets near-limits) at no cost to the rest
C_CHECK_EVERY = 5
#: biased restarts: a joint near a limit is drawn within this fraction of its range from it
NEAR_SHARE = 0.1
#: every NEAR_EVERY-th restart is biased: each joint whose range is under 2 pi is put near one of
#: its limits with probability NEAR_JOINT (bench/bench_ik.py --targets near-limits: the tail of
#: the near-limit targets shortens, the uniform ones are unaffected within the noise)
NEAR_EVERY = 3
NEAR_JOINT = 0.5
#: the exported Python ``ik``'s default time budget [s]: it restarts until then
EXPORTED_TIME_BUDGET = 0.01
CFLAGS = ["-O3", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror"]


def _template_env():
    from .render import environment   # the codegen's strict jinja2 environment (templates/*.j2)
    return environment()


def _c_number(x: float) -> str:
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(float(x))


def _py_list(values) -> str:
    """A Python list literal that evaluates without imports (no bare ``inf``: continuous joints)."""
    return "[" + ", ".join(f"float({repr(str(float(v)))})" if math.isinf(v) else repr(float(v))
                           for v in values) + "]"


def _step_code(robot, prefix):
    """CasADi's C of the plain step and of the step with joints held (both ``static``, row-major T)."""
    import casadi as ca
    from .linkage import internal
    f = ik_fast.step_function(robot, name=f"{prefix}ik_step_cs", row_major=True)
    g = ik_fast.step_function(robot, name=f"{prefix}ik_step_held_cs", row_major=True, fixed=True)
    h = ik_fast.step_function(robot, name=f"{prefix}ik_step_masked_cs", row_major=True, fixed=True, weighted=True)
    from .c import CODEGEN_OPTIONS
    cg = ca.CodeGenerator(f"{prefix}ik_step.c", dict(CODEGEN_OPTIONS))
    for fn in (f, g, h):
        cg.add(fn)
    sizes = {k: max(1, *(int(getattr(fn, k)()) for fn in (f, g, h))) for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
    return sizes, internal(cg.dump()).rstrip() + "\n"


def _continuous(robot) -> list:
    """1 for a revolute joint without limits (its IK result is wrapped into (-pi, pi]), else 0."""
    from ..model import JointType
    return [int(j.type is JointType.REVOLUTE and math.isinf(lo) and math.isinf(hi))
            for j, lo, hi in zip(robot.coordinates, robot.lower, robot.upper)]


@fragment("ik", needs=("fk", "jacobian"),
          summary="NAME_ik(T_target, q0, ...): damped-least-squares IK in C with restarts, and NAME.ik in Python")
def ik_fragment(robot, name: str) -> dict:
    """The ``c``, ``h``, ``py`` texts of ``--functions ik`` for the export ``name`` (its library and symbols)."""
    if name != robot.name:            # the fragment names its library after robot.name
        robot = copy.copy(robot)
        robot.name = name
    frag = render_ik_c(robot, f"{name}_")
    return {k: str(frag[k]).rstrip("\n") for k in ("c", "h", "py")}


def render_ik_c(robot, prefix: str | None = None) -> dict:
    """``dict(c=..., h=..., py=...)`` for the exported IK of ``robot`` (see the module doc).

    ``prefix`` starts every C symbol (default ``"<robot.name>_"``): ``<prefix>ik``, ``<prefix>ik_step``.
    """
    from ..version import __version__
    prefix = f"{robot.name}_" if prefix is None else prefix
    sizes, step = _step_code(robot, prefix)
    n = robot.n
    sig = f"int {prefix}ik("
    ctx = dict(
        robot_name=robot.name, version=__version__, spec_hash=robot.spec_hash, prefix=prefix,
        PREFIX=prefix.upper(), n=n, step_code=step, pad_masked=" " * len(f"int {prefix}ik_masked("), lam0=repr(ik_fast.LAMBDA0), max_step=repr(ik_fast.MAX_STEP),
        lower=", ".join(_c_number(v) for v in robot.lower), upper=", ".join(_c_number(v) for v in robot.upper),
        check_every=C_CHECK_EVERY, polish=POLISH, near_share=repr(NEAR_SHARE), near_every=NEAR_EVERY, near_joint=repr(NEAR_JOINT),
        near_share_py=repr(NEAR_SHARE), time_budget_py=repr(EXPORTED_TIME_BUDGET), continuous_py=repr(_continuous(robot)), continuous=_continuous(robot), **sizes,
        stall_ratio=repr(ik_fast.STALL_RATIO), pad=" " * len(sig),
        lower_py=_py_list(robot.lower), upper_py=_py_list(robot.upper),
        lam0_py=repr(ik_fast.LAMBDA0), max_step_py=repr(ik_fast.MAX_STEP),
        library=f"lib{robot.name}.so",
    )
    env = _template_env()
    return {k: env.get_template(f"ik.{k}.j2").render(**ctx) for k in ("c", "h", "py")}


# ----------------------------------------------------------------------------
# the compiled solver used by symkin.ik(..., backend="c")


class CompiledIK:
    """ctypes wrapper of a compiled ``<prefix>ik_masked`` (see ``ik.h.j2`` for the C signature).

    The argument buffers and their pointers are made once; a call copies the inputs in
    (a few microseconds of Python around the C).
    """

    def __init__(self, path, prefix, n):
        self.path = str(path)
        self.n = n
        self._lib = ctypes.CDLL(self.path)
        fn = getattr(self._lib, f"{prefix}ik_masked")
        dp = ctypes.POINTER(ctypes.c_double)
        ip = ctypes.POINTER(ctypes.c_int)
        fn.argtypes = [dp, ip, dp, dp, dp, ctypes.c_double, ctypes.c_int, ctypes.c_int, ctypes.c_double,
                       ctypes.c_ulonglong, dp, dp, ip, ip]
        fn.restype = ctypes.c_int
        self._fn = fn
        self._T = np.zeros((4, 4))
        self._in = np.zeros((3, n))          # q0, lower, upper
        self._q = np.zeros(n)
        self._err = np.zeros(2)
        self._mask = (ctypes.c_int * 6)()
        self._it = ctypes.c_int(0)
        self._att = ctypes.c_int(0)
        base = self._in.ctypes.data
        size = ctypes.sizeof(ctypes.c_double) * n
        self._ptrs = (self._T.ctypes.data_as(dp), ctypes.cast(base, dp), ctypes.cast(base + size, dp),
                      ctypes.cast(base + 2 * size, dp), self._q.ctypes.data_as(dp), self._err.ctypes.data_as(dp),
                      ctypes.byref(self._it), ctypes.byref(self._att))

    def __call__(self, T_target, q0, lower, upper, tolerance=1e-5, max_iterations=100, max_attempts=1,
                 time_budget=0.0, seed=0, mask=None):
        """``(status, q, err[2], iterations, attempts)``; ``T_target`` any 4x4 array (copied row-major);
        ``mask`` 6 flags (x, y, z, rx, ry, rz) or None for the full pose."""
        self._T[...] = T_target
        self._in[0] = q0
        self._in[1] = lower
        self._in[2] = upper
        if mask is not None:
            self._mask[:] = [int(bool(m)) for m in mask]
        T, q0p, lop, hip, qp, ep, itp, attp = self._ptrs
        status = self._fn(T, None if mask is None else self._mask, q0p, lop, hip, float(tolerance),
                          int(max_iterations), int(max_attempts), float(time_budget),
                          int(seed) & 0xFFFFFFFFFFFFFFFF, qp, ep, itp, attp)
        return status, self._q.copy(), self._err.copy(), self._it.value, self._att.value


def compiled_ik(robot) -> CompiledIK:
    """Compile (once, cached on disk by the source's hash, and on the robot) and load the C solver."""
    key = ("ik", "compiled",)

    def compute():
        if toolchain.find_compiler() is None:
            raise RuntimeError("backend 'c' needs a C compiler (cc, gcc or clang on PATH, or $CC)")
        prefix = "symkin_ik_"
        texts = render_ik_c(robot, prefix)
        lib = toolchain.build_cached(texts["c"], f"ik_{robot.name}", CFLAGS)
        solver = CompiledIK(lib, prefix, robot.n)
        return solver
    return robot.memo.get(key, compute)
