"""CasADi ``Function`` s of a robot by quantity name (``robot.function("M")``), their fast
NumPy callables (``robot.numeric("M")``), and the checked value at one state that ``symkin eval``
prints (``robot.evaluate("M", q)``: inputs checked by :mod:`symkin.units`, problems raise
:class:`symkin.errors.InputError` with a message for the user).

The quantities are declared in :mod:`symkin.quantities` on their builders
(:mod:`symkin.kinematics.builders`, :mod:`symkin.dynamics.builders`, ..., all imported here), so
the table is complete wherever this module is. Functions are cached on the robot (``robot.memo``).
"""
from __future__ import annotations

import inspect

import casadi as ca
import numpy as np

from .dynamics import builders as _dynamics  # noqa: F401  (registers M, C, g, tau, qdd, ...)
from .kinematics import builders as _kinematics  # noqa: F401  (registers fk, jacobian, ...)
from .dynamics import derivative_builders as _derivatives  # noqa: F401  (dtau_dq, ..., Minv, rnea_derivatives)
from .dynamics import centroidal as _centroidal  # noqa: F401  (com, jacobian_com, Ag, dAg_v, integrate, difference)
from .identification import base_parameters as _base  # noqa: F401  (registers base_regressor)
from .identification import regressor as _identification  # noqa: F401  (registers regressor)
from .constraints import builders as _constraints  # noqa: F401  (constraint, constraint_jacobian, ..., M_reduced)
from .errors import InputError
from .kinematics.sx import chain_sx
from .quantities import (CORE, MODULE_ORDER, QUANTITIES, Quantity, builder, evaluable,  # noqa: F401
                         evaluable_quantity, exportable, quantity_table, users_of)

#: the listings (eval's choices, --functions, the docs table) follow this order, whatever was imported first
MODULE_ORDER[:] = [_dynamics.__name__, _kinematics.__name__, _derivatives.__name__, _centroidal.__name__,
                   _identification.__name__, _base.__name__]
from .suggest import QUANTITY_ALIASES, did_you_mean
from .units import configuration, expected_sizes, revolute_mask, vector


def function(robot, quantity: str, **opts) -> ca.Function:
    """The CasADi Function of ``quantity`` (``fk``, ``jacobian``, ``M``, ``C``, ``g``, ``tau``, ``qdd``, ...)."""
    if quantity not in QUANTITIES:
        raise ValueError(f"unknown quantity {quantity!r}{did_you_mean(quantity, QUANTITIES, QUANTITY_ALIASES)} "
                         f"(quantities: {', '.join(QUANTITIES)})")
    if opts.get("link", 0) is None:
        del opts["link"]                      # the default: the single tip
    elif "link" in opts:
        opts["link"] = robot.link(opts["link"]).name
        if robot.tips == [opts["link"]]:
            del opts["link"]
    build = QUANTITIES[quantity].builder_for(robot)
    # an option given at its default is the default: robot.function("tau") and ("tau", friction=True) are one
    # build (the export asks for the one, the C parts of aba_derivatives for the other)
    opts = {k: v for k, v in opts.items() if not _is_default(build, k, v)}
    key = ("functions", quantity, tuple(sorted(opts.items())))

    def compute():
        chain, s = chain_sx(robot)
        return build(robot, chain, s, **opts)
    return robot.memo.get(key, compute)


def _is_default(build, name, value) -> bool:
    """Whether ``value`` is the default of the builder's keyword ``name`` (the same type and equal)."""
    p = inspect.signature(build).parameters.get(name)
    if p is None or p.default is inspect.Parameter.empty:
        return False
    d = p.default
    return value is d or (type(value) is type(d) and isinstance(d, (bool, int, float, str)) and value == d)


class NumericFunction:
    """A CasADi Function called through a preallocated buffer: NumPy in, NumPy out, ~1 µs overhead.

    ``fn(q, ...)`` returns a fresh array: 2-D for matrix quantities (fk, jacobian, M, C, ...,
    even when a dimension is 1), 1-D for vector quantities (g, tau, qdd, statics), a float for
    scalars. A batch -- an input of shape ``(N, size)``, e.g. ``N`` configurations ``(N, n)`` --
    returns the ``N`` results stacked on a leading axis (``(N, 4, 4)`` for fk, ``(N, n)`` for tau,
    ``(N,)`` for a scalar); inputs given once (a single vector) are used for every row. Not
    re-entrant: one call at a time per object.
    """

    def __init__(self, f: ca.Function, matrix: bool = True):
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
        if len(args) != len(self._args):
            raise TypeError(f"{self.function.name()} takes {len(self._args)} arguments, got {len(args)}")
        arrays = [np.asarray(x, dtype=float) for x in args]
        rows = {a.shape[0] for a, size in zip(arrays, self._sizes) if a.ndim == 2 and a.size != size
                and a.shape[1] == size}
        if not rows:
            return self._one(arrays)
        if len(rows) > 1:
            raise ValueError(f"{self.function.name()}: batched inputs of different lengths {sorted(rows)}")
        n_rows = rows.pop()
        batched = [a.ndim == 2 and a.size != size and a.shape[1] == size for a, size in zip(arrays, self._sizes)]
        results = [self._one([a[i] if b else a for a, b in zip(arrays, batched)]) for i in range(n_rows)]
        if isinstance(results[0], tuple) if results else False:
            return tuple(np.stack([r[k] for r in results]) for k in range(len(results[0])))
        return np.stack([np.asarray(r, dtype=float) for r in results]) if results else np.zeros((0,))

    def _one(self, args):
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


def numeric(robot, quantity: str, deg: bool = False, **opts):
    """The fast NumPy callable of ``robot.function(quantity, **opts)`` (cached): NumPy in, NumPy out,
    one state or a batch (:class:`NumericFunction`). ``deg=True``: the callable reads the revolute
    entries of ``q`` (its first input) in degrees (prismatic entries stay metres; results stay SI)."""
    if deg:
        return DegreesFunction(robot, quantity, numeric(robot, quantity, **opts))
    if opts.get("link", 0) is None:
        del opts["link"]
    key = ("numeric", quantity, tuple(sorted(opts.items())))
    return robot.memo.get(key, lambda: NumericFunction(function(robot, quantity, **opts),
                                                       matrix=not QUANTITIES[quantity].vector))


class DegreesFunction:
    """A :class:`NumericFunction` whose first input ``q`` has its revolute entries in degrees (a multi-DoF
    joint's entries as they are: :func:`symkin.units.revolute_mask`)."""

    def __init__(self, robot, quantity, fn):
        if QUANTITIES[quantity].inputs[:1] != ("q",):
            raise ValueError(f"deg=True converts q; {quantity} does not take q first")
        self.function = fn.function
        self._fn = fn
        self._mask = np.array(revolute_mask(robot), dtype=bool)

    def __call__(self, q, *rest):
        q = np.array(q, dtype=float)
        if q.shape[-1:] == self._mask.shape:
            q[..., self._mask] = np.radians(q[..., self._mask])
        return self._fn(q, *rest)


def evaluate(robot, quantity, q, qd=None, qdd=None, tau=None, frame="base", point=None,
             params=None, friction=True, wrench=None, link=None):
    """The value of ``quantity`` (a name of :func:`symkin.quantities.evaluable`) at one state, NumPy."""
    spec = evaluable_quantity(quantity)
    if params:
        try:
            robot = robot.with_parameters(params)
        except KeyError as exc:
            raise InputError(str(exc.args[0])) from None
    needed = robot.kinematic_symbols() if spec.kinematic else set(robot.free_parameters)
    missing = [s for s in robot.free_parameters if s in needed]
    if missing:
        raise InputError(f"parameter {missing[0]} has no value; give it with --param {missing[0]}=VALUE")
    # parameters the quantity does not depend on are passed as NaN (they cannot reach the result)
    pvec = [float("nan")] * len(robot.free_parameters)
    n = robot.n
    given = {"q": configuration(robot, q), "qd": qd, "qdd": qdd, "tau": tau, "wrench": wrench}   # q checked always
    args = []
    for k in spec.inputs:
        if given[k] is None:
            raise InputError(f"{quantity} needs --{k}")
        if k == "wrench":
            args.append(vector(wrench, 6, "wrench", "a wrench is FX,FY,FZ,MX,MY,MZ (force first)"))
        elif k == "q":
            args.append(given[k])
        else:
            args.append(vector(given[k], n, k, expected_sizes(robot, "nv") if robot.multi_dof else None))
    opts = {}
    if "frame" in spec.options:
        opts["frame"] = str(frame)
    if "friction" in spec.options:
        opts["friction"] = bool(friction)
    if "link" in spec.options:
        try:
            opts["link"] = robot.link(link).name
        except ValueError as exc:
            raise InputError(str(exc).replace("link=...", "--link")) from None
    elif link is not None:
        raise InputError(f"{quantity} takes no --link (it is a quantity of the whole robot)")
    try:
        f = robot.numeric(quantity, **opts)
    except ValueError as exc:           # the quantity does not exist for this robot (a builder refused)
        raise InputError(f"{quantity}: {exc}") from None
    out = np.asarray(f(*args, *_p(pvec)))
    if "point" in spec.extras and point is not None:        # fk: the point's world coordinates
        p = vector(point, 3, "point", "a point is X,Y,Z in tool coordinates")
        return out[0:3, 0:3] @ p + out[0:3, 3]
    return out


def _p(pvec):
    return [pvec] if pvec else []
