"""Batch evaluation of a quantity over many states: a log (files), or arrays in memory.

``symkin.batch.evaluate(robot, "tau", dataset)`` evaluates ``robot.function(name)`` at every state
of ``dataset``:

* a file, a glob or a list of them (``.csv``, ``.parquet``, ``.npz``, columns named as ``identify``
  reads them: ``q_1..q_n`` and, as the quantity needs them, ``qd_*``, ``qdd_*``, ``tau_*``; a ``t``
  column is carried over), read in chunks; with a floating base (``nq != nv``) ``q_1..q_nq`` hold the
  configuration with its unit quaternions (a row with a non-unit one is an error naming it) and the
  rates and torques ``nv`` columns;
* a mapping of arrays ``{"q": (N, n), "qd": ..., ...}``.

It returns the values, ``(N, rows)`` for a vector quantity, ``(N, rows, cols)`` for a matrix one
(``N`` values for a scalar), or with ``out="values.parquet"`` (or ``.csv``) streams them to that
file, chunk by chunk, and returns the number of rows written: columns ``t`` (when the input has it),
then ``NAME_1..NAME_r`` (a vector) or ``NAME_i_j`` (a matrix, 1-based), written to a temporary file
renamed at the end (an error leaves nothing). Each chunk runs the function compiled to C once
(cached on disk) and mapped over :data:`BLOCK` states; CasADi's virtual machine without a compiler.
The command line is ``symkin eval ROBOT QUANTITY --input FILE_OR_GLOB... --out OUT.parquet|csv``.

:mod:`.logs` reads the logs (CSV, Parquet, NPZ; identification streams them too) and :mod:`.cluster`
runs them on Dask (``--dask``): one task per file, or per piece of :data:`TASK_ROWS` rows of a larger
one (a Parquet file at its row groups, a CSV at line starts, an NPZ at rows).
"""
from __future__ import annotations

import os
import re

import numpy as np

from ..errors import InputError
from ..suggest import QUANTITY_ALIASES, did_you_mean

#: states per evaluation of the mapped function
BLOCK = 4096
#: rows per Dask task at least: a larger file is cut into pieces (:func:`~symkin.batch.logs.pieces`)
TASK_ROWS = 1 << 20


class BlockFunction:
    """``f`` (an SX Function of vector inputs) densified, compiled to C when a compiler is there, and
    mapped over :data:`BLOCK` states; called with ``(k, size_in)`` arrays (``k <= BLOCK``) it returns
    ``(k, rows, cols)`` values."""

    def __init__(self, f, tag, m=BLOCK, warn=True):
        import casadi as ca
        from ..engines.casadi import bound_buffers
        x = f.sx_in()
        tag = re.sub(r"\W", "_", tag)
        y = f(*x)
        dense = ca.Function(f"{tag}_dense", x, [ca.densify(y if f.n_out() == 1 else y[0])])
        self.backend = "casadi"
        try:
            from .. import toolchain as compiled
            dense = compiled.compiled_functions([dense], tag)[0]
            self.backend = "c"
        except (RuntimeError, OSError) as exc:
            if warn:
                import warnings
                reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                warnings.warn(f"{reason}: {f.name()} is evaluated in CasADi's virtual machine instead of compiled C, "
                              f"slower (same numbers); install a C compiler for the fast path", stacklevel=2)
        self.m = m
        self.rows, self.cols = f.size1_out(0), f.size2_out(0)
        self.sizes = [f.size1_in(i) * f.size2_in(i) for i in range(f.n_in())]
        (self._buf, self._run), self._ins, self._out = bound_buffers(dense.map(m, "serial"))

    def __call__(self, *args):
        k, m = len(args[0]), self.m
        for a, x in zip(self._ins, args):
            x = np.asarray(x, float).reshape(k, -1)
            if k < m:
                x = np.vstack([x, np.repeat(x[-1:], m - k, axis=0)])
            a[:] = x.reshape(-1)             # (m, size) C order = size x m column-major
        self._run()
        # the output rows x (m cols) column-major: [state, col, row]
        return self._out.reshape(m, self.cols, self.rows)[:k].transpose(0, 2, 1).copy()


def block_function(robot, name, **opts):
    """The :class:`BlockFunction` of ``robot.function(name, **opts)`` (cached on the robot)."""
    key = ("functions", "batch_block", name, tuple(sorted(opts.items())))

    def compute():
        f = robot.function(name, **opts)
        return BlockFunction(f, f"symkin_{robot.name}_{f.name()}_batch")
    return robot.memo.get(key, compute)


def _inputs(name):
    from ..quantities import QUANTITIES
    if name not in QUANTITIES:
        from ..quantities import evaluable
        raise InputError(f"unknown quantity {name!r}{did_you_mean(name, evaluable(), QUANTITY_ALIASES)} "
                         f"(quantities: {', '.join(evaluable())})")
    ins = tuple(QUANTITIES[name].inputs)
    bad = [i for i in ins if i not in ("q", "qd", "qdd", "tau")]
    if bad:
        raise InputError(f"{name} takes {', '.join(bad)}, which a log has no column for; batch evaluation "
                         f"covers the quantities of q, qd, qdd and tau")
    return ins


def columns(name, rows, cols, kind):
    """The output column names of ``name`` (see the module docstring)."""
    if kind == "scalar" or rows * cols == 1:
        return [name]
    if kind != "matrix":
        return [f"{name}_{i + 1}" for i in range(rows * cols)]
    return [f"{name}_{i + 1}_{j + 1}" for i in range(rows) for j in range(cols)]


def evaluate(robot, name, dataset, out=None, chunk=None, friction=True, dask=None, force=False):
    """The values of quantity ``name`` over ``dataset``, or (``out``) the number of rows written to it
    (see the module docstring; an existing ``out`` is replaced only when it is an earlier output of
    ``symkin eval``, or with ``force``). ``dask`` (an address, ``local:N`` or a ``distributed.Client``):
    one task per file evaluates it on a worker; the client writes the files' values in order."""
    from ..quantities import QUANTITIES
    from . import logs
    ins = _inputs(name)
    if robot.free_parameters:
        names = ", ".join(map(str, robot.free_parameters))
        raise InputError(f"parameters {names} have no value; give them with --param NAME=VALUE")
    opts = {"friction": friction} if "friction" in QUANTITIES[name].options else {}
    F = block_function(robot, name, **opts)
    kind = QUANTITIES[name].kind
    names = columns(name, F.rows, F.cols, kind)
    chunk = chunk or logs.CHUNK
    if isinstance(dataset, dict):
        arrays = [np.atleast_2d(np.asarray(dataset[k], float)) for k in ins]
        for k, a in zip(ins, arrays):
            if a.shape[1] != _width(robot, k):
                raise InputError(f"{k}: {a.shape[1]} columns; {robot.name} has {'nq' if k == 'q' else 'nv'} = "
                                 f"{_width(robot, k)}")
        if robot.multi_dof and "q" in ins:
            check_unit(robot, "q", 0, arrays[ins.index("q")])
        vals = np.concatenate([F(*(a[s:s + BLOCK] for a in arrays)) for s in range(0, len(arrays[0]), BLOCK)]) \
            if len(arrays[0]) else np.zeros((0, F.rows, F.cols))
        return _shape(vals, kind)
    files = logs.expand([dataset] if isinstance(dataset, (str, os.PathLike)) else list(dataset))
    if out is not None and os.path.abspath(out) in {os.path.abspath(f) for f in files}:
        raise InputError(f"--out {out}: it is one of the input files; write the values elsewhere")
    need = [f"{k}_{i}" for k in ins for i in range(1, _width(robot, k) + 1)]
    first_cols = None
    for f in files:
        cols = logs.header(f)
        missing = [c for c in need if c not in cols]
        if missing:
            sizes = ", ".join(f"{k}_1..{k}_{_width(robot, k)}" for k in ins)
            conv = (f"; {robot.name} has nq = {robot.nq} (q: the quaternions, w last) and nv = {robot.nv} "
                    f"(the rates, tau)" if robot.nq != robot.nv else "")
            raise InputError(f"{f}: no column{'s' if len(missing) > 1 else ''} {', '.join(missing[:6])} "
                             f"({name} needs {sizes}{conv})")
        has_t = "t" in cols
        if first_cols is None:
            first_cols = (cols, has_t)
        elif has_t != first_cols[1]:
            raise InputError(f"{f}: its columns differ from {files[0]}'s (one has t, the other not)")
    has_t = first_cols[1]
    lay = logs.Layout(tuple((["t"] if has_t else []) + need), False)

    def chunks():
        if dask is not None:
            from .cluster import map_tasks
            work = [(name, opts, f, lay, ins, chunk, part) for f in files
                    for part in logs.pieces(f, logs.rows(f, exact=True, names=lay.names), TASK_ROWS)]
            for values in map_tasks(robot, _file_values, work, dask):
                yield from values
            return
        for f in files:
            yield from _file_values(robot, name, opts, f, lay, ins, chunk)
    if out is None:
        got = [v for _, v in chunks()]
        vals = np.concatenate(got) if got else np.zeros((0, F.rows * F.cols))
        return _shape(vals.reshape(-1, F.rows, F.cols), kind)
    return write_table(out, (["t"] if has_t else []) + names, chunks(), force=force)


def _width(robot, kind) -> int:
    """Columns of one input: ``nq`` for ``q``, ``nv`` for the rates and torques."""
    return robot.nq if kind == "q" else robot.nv


def check_unit(robot, path, start, Q):
    """An :class:`InputError` naming the first row of ``Q`` whose quaternions are not unit (to 1e-6)."""
    from ..floating import unit_errors
    for r in range(len(Q)):
        bad = unit_errors(robot, Q[r])
        if bad:
            jn, nrm = bad[0]
            line = f" (line {start + r + 2})" if str(path).lower().endswith(".csv") else ""
            raise InputError(f"{path} row {start + r + 1}{line}: the quaternion of joint {jn!r} has norm {nrm:.6g}, "
                             f"not 1 (q_{{i}} columns of a multi-DoF joint hold a unit quaternion; symkin does not "
                             f"normalise it)")


def _file_values(robot, name, opts, path, lay, ins, chunk, part=None):
    """``(t or None, values)`` per chunk of one file, or of its :class:`~symkin.batch.logs.Span`
    ``part`` (a list: what a Dask task returns)."""
    from . import logs
    F = block_function(robot, name, **opts)
    has_t = lay.names[0] == "t"
    out = []
    widths = [_width(robot, k) for k in ins]
    for start, arr in logs.blocks(path, lay, chunk, part):
        parts, at = [], 1 if has_t else 0
        for w in widths:
            parts.append(arr[:, at:at + w])
            at += w
        if robot.multi_dof and "q" in ins:
            check_unit(robot, path, start, parts[ins.index("q")])
        vals = np.concatenate([F(*(p[s:s + BLOCK] for p in parts)) for s in range(0, len(arr), BLOCK)])
        out.append(((arr[:, 0].copy() if has_t else None), vals.reshape(len(arr), -1)))
    return out


def _shape(vals, kind):
    if kind == "scalar":
        return vals.reshape(len(vals))
    if kind != "matrix":
        return vals.reshape(len(vals), -1)
    return vals


def write_table(path, names, chunks, force=False) -> int:
    """Write ``(t or None, values)`` chunks as a table to ``path`` (``.parquet`` or ``.csv``) through
    symkin's output layer (a temporary file renamed at the end, never through a link, an existing file
    only when it is an earlier ``symkin eval`` output or with ``force``); the number of rows."""
    from ..output import write_file
    low = str(path).lower()
    if not low.endswith((".parquet", ".pq", ".csv")):
        raise InputError(f"--out {path!r}: batch values are written as .parquet or .csv")
    rows = 0

    def fill(tmp):
        nonlocal rows
        if low.endswith(".csv"):
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(",".join(names) + "\n")
                for t, v in chunks:
                    block = v if t is None else np.column_stack([t, v])
                    if not np.all(np.isfinite(block)):
                        raise InputError(f"--out {path}: a value is not finite (an overflow of the inputs); "
                                         f"nothing written")
                    np.savetxt(fh, block, delimiter=",", fmt="%.17g")
                    rows += len(block)
        else:
            from .logs import require_pyarrow
            require_pyarrow("writing Parquet")
            import pyarrow as pa
            import pyarrow.parquet as pq
            schema = pa.schema([(c, pa.float64()) for c in names])
            with pq.ParquetWriter(str(tmp), schema) as w:
                for t, v in chunks:
                    block = v if t is None else np.column_stack([t, v])
                    w.write_table(pa.Table.from_arrays([pa.array(block[:, k]) for k in range(block.shape[1])],
                                                       schema=schema))
                    rows += len(block)
    write_file(path, "eval", fill, force=force)
    return rows
