"""Measured data for identification: the CSV file, its checks, and the rates estimated from positions.

The CSV has a header row and the columns ``t, q_1..q_n, tau_1..tau_n`` (1-based, SI units),
optionally ``qd_1..qd_n`` and ``qdd_1..qdd_n`` (all of a kind or none); other columns are ignored.
Without ``qd``/``qdd`` they are estimated as the identification literature does (Gautier's
"parallel filtering"): the positions go through a zero-phase low-pass filter (4th-order Butterworth
run forwards and backwards, ``scipy.signal.sosfiltfilt``) at ``cutoff`` Hz and are differentiated
by central differences; the torques go through the same filter, so that noise above the cut-off
leaves both sides of ``tau = Y pi`` alike; the first and last :data:`EDGE` samples are dropped (the
one-sided differences there). Every problem is an :class:`~symkin.errors.InputError` naming the
file, the line and the column.
"""
from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..limits import MAX_DATA_BYTES, MAX_DATA_ROWS, MAX_DATA_VALUE, MAX_HEADER_CHARS, MIN_TIME_STEP

#: a number as urdfdom reads one: ASCII decimal, optional sign, fraction and exponent (no ``1_0``,
#: no ``0x1F``, no fullwidth or Arabic-Indic digits, no ``inf``/``nan``)
NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: the bytes a data row may hold (the fast path parses only files made of these)
_PLAIN = re.compile(rb"[0-9eE.+\-,\s]*")

#: samples dropped at each end after estimating the rates
EDGE = 5
#: the default cut-off, Hz (at most a fifth of the sampling rate)
CUTOFF = 10.0
#: the lowest cut-off, as a fraction of the sampling rate (below it Butterworth's design is singular)
MIN_CUTOFF = 1e-6


def _brief(text, limit=40):
    return repr(text) if len(text) <= limit else repr(text[:limit]) + "..."


@dataclass
class Samples:
    """``N`` samples of a trajectory: ``t`` (N,), ``q``, ``qd``, ``qdd``, ``tau`` (N, n)."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    estimated: bool = False     # qd and qdd came from filtered positions
    cutoff: float | None = None

    @property
    def N(self) -> int:
        return len(self.t)


def read_csv(path, n: int, cutoff: float | None = None, name: str | None = None, robot=None) -> Samples:
    """Read and check ``path`` for a robot with ``n`` joints; estimate the rates when absent.

    ``robot`` with ``nq != nv`` (a floating base): :func:`read_floating_csv`."""
    if robot is not None and robot.nq != robot.nv:
        return read_floating_csv(path, robot, name)
    where = name or str(path)
    _check_size(path, where)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            line = fh.readline(MAX_HEADER_CHARS + 1)
        if len(line) > MAX_HEADER_CHARS:
            raise InputError(f"{where}: the header row is longer than {MAX_HEADER_CHARS} characters")
        first = next(csv.reader([line]), None)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{where}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    if not first:
        raise InputError(f"{where}: the file is empty (it needs a header row: t, q_1..q_{n}, tau_1..tau_{n})")
    header = [h.strip() for h in first]
    col = {h: k for k, h in enumerate(header)}
    if "t" not in col:
        raise InputError(f"{where}: no column 't' (the header has {', '.join(header[:8]) or 'nothing'}); "
                         f"identify reads t, q_1..q_{n}, tau_1..tau_{n}")
    for kind in ("q", "tau"):
        m = _count(col, kind)
        if m != n:
            if m == 0:
                raise InputError(f"{where}: no columns {kind}_1..{kind}_{n} (identify reads t, q_1..q_{n}, "
                                 f"tau_1..tau_{n})")
            raise InputError(f"{where} has {kind}_1..{kind}_{m} ({m} joints); the robot has {n} joints")
    rates = {kind: _count(col, kind) for kind in ("qd", "qdd")}
    for kind, m in rates.items():
        if m not in (0, n):
            raise InputError(f"{where} has {kind}_1..{kind}_{m}; give all {n} {kind} columns or none")
    names = ["t"] + [f"{k}_{i}" for k in ("q", "tau") + tuple(k for k in ("qd", "qdd") if rates[k])
                     for i in range(1, n + 1)]
    idx = [col[c] for c in names]
    data = _fast(path, idx, len(header))
    if data is None:                       # something to report: find it, line by line
        data = _slow(path, where, header, names, idx)
    return _samples(data, n, rates, cutoff, where)


def _check_size(path, where):
    """At most :data:`MAX_DATA_BYTES` bytes and :data:`MAX_DATA_ROWS` rows, counted before parsing."""
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        raise InputError(f"{where}: cannot read: {exc.strerror or exc}") from None
    if size > MAX_DATA_BYTES:
        raise InputError(f"{where}: {size} bytes; identify reads at most {MAX_DATA_BYTES // 1_000_000} MB "
                         f"(docs/cli.md, 'Bounds')")
    rows = -1
    last = b"\n"
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            rows += block.count(b"\n")
            last = block[-1:]
            if rows > MAX_DATA_ROWS:
                raise InputError(f"{where}: more than {MAX_DATA_ROWS} data rows; identify reads at most "
                                 f"{MAX_DATA_ROWS} in memory (docs/cli.md, 'Bounds'): stream it with --chunk-rows, or subsample it")
    if last != b"\n":
        rows += 1
    if rows > MAX_DATA_ROWS:
        raise InputError(f"{where}: more than {MAX_DATA_ROWS} data rows; identify reads at most "
                         f"{MAX_DATA_ROWS} in memory (docs/cli.md, 'Bounds'): stream it with --chunk-rows, "
                         f"or subsample it")


def _fast(path, idx, width):
    """The columns ``idx`` by NumPy's parser, or ``None`` when a row is short, a value is not a
    number as written in decimal, or not finite (the slow path then names it)."""
    with open(path, "rb") as fh:
        fh.readline()
        if not _PLAIN.fullmatch(fh.read()):
            return None
    try:
        with open(path, encoding="utf-8") as fh:
            data = np.loadtxt(fh, delimiter=",", skiprows=1, ndmin=2)
    except (ValueError, UnicodeDecodeError):
        return None
    if data.size == 0:
        return np.empty((0, len(idx)))
    if data.shape[1] != width or not np.all(np.isfinite(data[:, idx])) or \
            np.any(np.abs(data[:, idx]) > MAX_DATA_VALUE):
        return None
    return data[:, idx]


def _slow(path, where, header, names, idx):
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{where}: cannot read: {exc}") from None
    data = np.empty((len(rows) - 1, len(names)))
    for r, row in enumerate(rows[1:]):
        line = r + 2
        if len(row) < len(header):
            raise InputError(f"{where} line {line}: {len(row)} values, the header has {len(header)} columns")
        for k, (c, j) in enumerate(zip(names, idx)):
            text = row[j].strip()
            if re.fullmatch(r"[+-]?(inf|infinity|nan)", text, re.IGNORECASE):
                raise InputError(f"{where} line {line}, column {c}: {text} is not a finite number "
                                 f"(remove or fill that row)")
            if not NUMBER.fullmatch(text):
                raise InputError(f"{where} line {line}, column {c}: {_brief(text)} is not a number (ASCII "
                                 f"decimal digits, '.', an optional exponent)")
            v = float(text)
            if not math.isfinite(v) or abs(v) > MAX_DATA_VALUE:
                raise InputError(f"{where} line {line}, column {c}: {_brief(text)} is beyond {MAX_DATA_VALUE:g} "
                                 f"in magnitude (docs/cli.md, 'Bounds'; SI units)")
            data[r, k] = v
    return data


def _samples(data, n, rates, cutoff, where):
    t = data[:, 0]
    if len(t) >= 2 and np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise InputError(f"{where} line {k + 3}: t = {t[k + 1]:g} does not increase (previous {t[k]:g})")
    if len(t) >= 2 and np.any(np.diff(t) < MIN_TIME_STEP):
        k = int(np.argmax(np.diff(t) < MIN_TIME_STEP))
        raise InputError(f"{where} line {k + 3}: the time step {t[k + 1] - t[k]:g} s is below {MIN_TIME_STEP:g} s "
                         f"(docs/cli.md, 'Bounds')")
    q, tau = data[:, 1:1 + n], data[:, 1 + n:1 + 2 * n]
    if rates["qd"] and rates["qdd"]:
        return Samples(t, q, data[:, 1 + 2 * n:1 + 3 * n], data[:, 1 + 3 * n:1 + 4 * n], tau)
    if rates["qd"] or rates["qdd"]:
        raise InputError(f"{where}: give both qd_i and qdd_i columns, or neither (then both are estimated)")
    return estimate_rates(t, q, tau, cutoff, where)


def _count(col, kind) -> int:
    m = 0
    while f"{kind}_{m + 1}" in col:
        m += 1
    return m


def estimate_rates(t, q, tau, cutoff=None, where="data") -> Samples:
    """Zero-phase low-pass ``q`` and ``tau`` at ``cutoff`` Hz, ``qd``, ``qdd`` by central differences
    (see the module docstring)."""
    try:
        from scipy.signal import butter, sosfiltfilt
    except ImportError:
        raise InputError(f"{where}: estimating qd and qdd needs SciPy's filters (pip install 'symkin[identify]'); "
                         f"or give qd_i and qdd_i columns") from None
    N = len(t)
    need = 2 * EDGE + 16
    if N < need:
        raise InputError(f"{where}: {N} samples; estimating qd and qdd needs at least {need} "
                         f"(or give qd_i and qdd_i columns)")
    dt = np.diff(t)
    h = float(np.mean(dt))
    if np.max(np.abs(dt - h)) > 0.01 * h:
        raise InputError(f"{where}: t is not uniformly sampled (steps from {dt.min():g} to {dt.max():g} s); "
                         f"estimating qd and qdd needs a fixed rate (or give qd_i and qdd_i columns)")
    fs = 1.0 / h
    cutoff = min(CUTOFF, fs / 5) if cutoff is None else float(cutoff)
    if not MIN_CUTOFF * fs <= cutoff < fs / 2:
        raise InputError(f"--cutoff {cutoff:g} Hz: must be from {MIN_CUTOFF * fs:g} Hz (a millionth of the sampling "
                         f"rate) to below half the sampling rate ({fs / 2:g} Hz)")
    try:
        sos = butter(4, cutoff, fs=fs, output="sos")
        qf = sosfiltfilt(sos, q, axis=0)
        tf = sosfiltfilt(sos, tau, axis=0)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise InputError(f"--cutoff {cutoff:g} Hz: the low-pass filter cannot be built at this rate ({exc})") from None
    qd = np.gradient(qf, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    s = slice(EDGE, N - EDGE)
    return Samples(t[s], qf[s], qd[s], qdd[s], tf[s], estimated=True, cutoff=cutoff)


def write_csv(path, t, columns: dict):
    """Write ``t`` and the named ``(N, n)`` arrays as ``NAME_1..NAME_n`` columns (1-based)."""
    header = ["t"]
    blocks = [np.asarray(t, float).reshape(-1, 1)]
    for name, arr in columns.items():
        arr = np.atleast_2d(np.asarray(arr, float))
        header += [f"{name}_{i + 1}" for i in range(arr.shape[1])]
        blocks.append(arr)
    data = np.hstack(blocks)
    if not np.all(np.isfinite(data)):
        raise InputError("the samples to write are not all finite numbers")
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in data:
            w.writerow([repr(float(x)) for x in row])


def read_floating_csv(path, robot, name: str | None = None) -> Samples:
    """The samples of a floating-base robot (``nq != nv``): the columns ``t``, ``q_1..q_nq`` (the base
    position and unit quaternion ``x, y, z, qx, qy, qz, qw`` first), ``qd_1..qd_nv`` and
    ``qdd_1..qdd_nv`` (the base velocity ``[v; w]`` in its own frame first, and its rate) and
    ``tau_1..tau_nv``, whose first six are the **base wrench** (force, then torque, in the base frame:
    zero while the robot flies, the contact wrenches' share ``J_c^T f`` otherwise). Every column is
    required: the rates are not estimated (finite differences of quaternions are not a velocity), and
    data with the joint torques alone are refused (the base rows are what identifies the parameters
    from base motion). Each quaternion must be unit to 1e-6 (an error names the line)."""
    from ..floating import unit_errors
    where = name or str(path)
    nq, nv = robot.nq, robot.nv
    joints = sum(1 for j in robot.coordinates if not j.multi_dof)
    _check_size(path, where)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            line = fh.readline(MAX_HEADER_CHARS + 1)
        first = next(csv.reader([line]), None) if len(line) <= MAX_HEADER_CHARS else None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{where}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    need = f"t, q_1..q_{nq}, qd_1..qd_{nv}, qdd_1..qdd_{nv}, tau_1..tau_{nv}"
    if not first:
        raise InputError(f"{where}: no header row; a floating-base robot's data has the columns {need}")
    col = {h.strip(): k for k, h in enumerate(first)}
    if "t" not in col:
        raise InputError(f"{where}: no column 't'; {robot.name} (a floating base) reads {need}")
    for kind, size in (("q", nq), ("qd", nv), ("qdd", nv), ("tau", nv)):
        m = _count(col, kind)
        if m == size:
            continue
        if kind == "tau" and m == joints:
            raise InputError(f"{where} has tau_1..tau_{m}, the joint torques only; {robot.name} has a floating base: "
                             f"give tau_1..tau_{nv}, the first six the wrench on the base (force, torque, base "
                             f"frame; zero in flight), then the {joints} joint torques")
        if kind in ("qd", "qdd") and m == 0:
            raise InputError(f"{where}: no columns {kind}_1..{kind}_{nv}; for a floating base identify reads the "
                             f"velocity v (the base's [v; w] in its own frame first) and its rate from the file "
                             f"(they are not estimated from quaternions): {need}")
        raise InputError(f"{where} has {kind}_1..{kind}_{m} ({m} columns); {robot.name} has "
                         f"{'nq' if kind == 'q' else 'nv'} = {size} (a floating base: {need})")
    names = ["t"] + [f"{k}_{i}" for k, size in (("q", nq), ("tau", nv), ("qd", nv), ("qdd", nv))
                     for i in range(1, size + 1)]
    idx = [col[c] for c in names]
    data = _fast(path, idx, len(first))
    if data is None:
        data = _slow(path, where, [h.strip() for h in first], names, idx)
    t = data[:, 0]
    if len(t) >= 2 and np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise InputError(f"{where} line {k + 3}: t = {t[k + 1]:g} does not increase (previous {t[k]:g})")
    q = data[:, 1:1 + nq]
    for r in range(len(t)):
        bad = unit_errors(robot, q[r])
        if bad:
            jn, nrm = bad[0]
            raise InputError(f"{where} line {r + 2}: the quaternion of joint {jn!r} has norm {nrm:.6g}, not 1")
    a = 1 + nq
    return Samples(t, q, data[:, a + nv:a + 2 * nv], data[:, a + 2 * nv:a + 3 * nv], data[:, a:a + nv])
