"""Identification as a sum over samples: the normal equations of a log, chunk by chunk.

Least squares need only ``W^T W``, ``W^T y`` and ``y^T y`` (``b x b``, ``b``, ``1``), and the weighted
fit the same per joint: :class:`Normal` holds, per joint ``j``, ``W_j^T W_j``, ``W_j^T y_j``,
``y_j^T y_j`` and the sample count, so a log streams (memory: the normal equations, ``n b^2``
doubles, plus one chunk) and distributes (each Dask task returns the sums of its :class:`Task`: a file,
or a piece of a large one). The sums are
those of :mod:`.accumulate` (blocks of states at fixed places of the log, double-double totals)
evaluated by the compiled kernel of :mod:`.kernel`; the in-memory ``identify`` sums the same blocks,
so every path hands :func:`~symkin.identification.estimation.solve` the same normal equations.

Rates from positions, window by window: the zero-phase filter (``sosfiltfilt``) runs over each
window of :func:`plan` (rows ``k S .. (k + 1) S`` of the file, ``S`` the chunk size) with
:func:`overlap` rows of the neighbouring windows on both sides (the filter's impulse response
decays below ``1e-16`` within them), so the samples kept equal the whole-file result to round-off,
and the windows are the same whatever reads the file (in chunks here, in pieces on Dask workers);
at a file's own ends the window is the file's end, handled exactly as for the whole file (odd
extension, ``EDGE`` samples dropped). Central differences need one neighbour, inside the overlap.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from . import data as dt
from ..batch import logs
from ..suggest import did_you_mean

#: the filter's transient is below this (relative) at the end of the overlap
DECAY = 1e-16


@dataclass
class Normal:
    """The normal equations of ``samples`` samples: per joint ``WtW[j]``, ``Wty[j]``, ``yty[j]``."""
    WtW: np.ndarray
    Wty: np.ndarray
    yty: np.ndarray
    samples: int = 0
    files: int = 0

    @classmethod
    def zeros(cls, n, b):
        return cls(np.zeros((n, b, b)), np.zeros((n, b)), np.zeros(n), 0, 0)

    def gram(self, weights=None) -> np.ndarray:
        """``sum_j w_j W_j^T W_j`` (``w = 1`` by default)."""
        return self.WtW.sum(axis=0) if weights is None else np.einsum("j,jab->ab", weights, self.WtW)

    def __add__(self, other):
        return Normal(self.WtW + other.WtW, self.Wty + other.Wty, self.yty + other.yty,
                      self.samples + other.samples, self.files + other.files)

    @property
    def n(self):
        return self.WtW.shape[0]

    def residual2(self, theta) -> np.ndarray:
        """Per joint ``|y_j - W_j theta|^2``."""
        quad = np.einsum("jab,a,b->j", self.WtW, theta, theta)
        return np.maximum(self.yty - 2 * self.Wty @ theta + quad, 0.0)


# ----------------------------------------------------------------------------
# rates chunk by chunk


def filter_of(h, cutoff, where="data"):
    """``(sos, cutoff)`` of the zero-phase filter of :func:`~symkin.identification.data.estimate_rates`
    at sampling step ``h``."""
    from scipy.signal import butter
    fs = 1.0 / h
    cutoff = min(dt.CUTOFF, fs / 5) if cutoff is None else float(cutoff)
    if not 0 < cutoff < fs / 2:
        raise InputError(f"--cutoff {cutoff:g} Hz: must be above 0 and below half the sampling rate ({fs / 2:g} Hz)")
    return butter(4, cutoff, fs=fs, output="sos"), cutoff


def overlap(sos) -> int:
    """Samples on each side of a chunk after which the filter's transient is below :data:`DECAY`
    (from its slowest pole), plus its padding and the differences' two neighbours."""
    from scipy.signal import sos2zpk
    _, p, _ = sos2zpk(sos)
    r = float(np.max(np.abs(p)))
    decay = math.ceil(math.log(DECAY) / math.log(r)) if 0 < r < 1 else 1000
    return decay + 3 * (2 * len(sos) + 1) + 4


def plan(rows, step) -> list:
    """The window boundaries of a file of ``rows`` rows: ``0, step, 2 step, ..., rows`` (each window
    filters its rows with :func:`overlap` rows more on both sides). The boundaries depend on the file
    alone, not on how it is read or cut into tasks, so every path filters the same windows."""
    return list(range(0, rows, max(int(step), 1))) + [rows]


def windows(chunks, L, rows, cuts):
    """From ``(first_row, array)`` chunks of one file of ``rows`` rows that cover its rows
    ``max(0, cuts[0] - L) .. min(rows, cuts[-1] + L)``: ``(window, lo, hi, first, last)`` per
    ``[cuts[k], cuts[k + 1])`` with ``window[lo:hi]`` those rows and ``L`` rows (or the file's end)
    around them; ``first``/``last``: the window holds the file's first/last row."""
    buf, buf_start, k = None, 0, 0
    for start, arr in chunks:
        if buf is None:
            buf, buf_start = arr, start
        else:
            buf = np.vstack([buf, arr])
        while k < len(cuts) - 1:
            o0, o1 = cuts[k], cuts[k + 1]
            w0, w1 = max(0, o0 - L), min(rows, o1 + L)
            if buf_start + len(buf) < w1:
                break
            yield buf[w0 - buf_start:w1 - buf_start], o0 - w0, o1 - w0, w0 == 0, w1 == rows
            k += 1
            if k < len(cuts) - 1:                    # keep what the next window needs
                keep = max(0, cuts[k] - L)
                if keep > buf_start:
                    buf, buf_start = buf[keep - buf_start:], keep
    if k < len(cuts) - 1:
        got = buf_start + (0 if buf is None else len(buf))
        raise InputError(f"file ends after row {got}, its lines counted {rows} rows")


def rates(win, lo, hi, first, last, sos, n):
    """``(t, q, qd, qdd, tau)`` of ``win[lo:hi]`` (columns ``t, q, tau``) by the zero-phase filter and
    central differences over the whole window; the file's first/last ``EDGE`` samples dropped."""
    from scipy.signal import sosfiltfilt
    t, q, tau = win[:, 0], win[:, 1:1 + n], win[:, 1 + n:1 + 2 * n]
    qf = sosfiltfilt(sos, q, axis=0)
    tf = sosfiltfilt(sos, tau, axis=0)
    qd = np.gradient(qf, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    a = max(lo, dt.EDGE) if first else lo
    b = min(hi, len(win) - dt.EDGE) if last else hi
    s = slice(a, b)
    return t[s], qf[s], qd[s], qdd[s], tf[s]


@dataclass(frozen=True)
class Task:
    """One piece of a log (one Dask task): the rows ``part`` of ``path`` (a
    :class:`~symkin.batch.logs.Span`, ``None``: the whole file), whose first sample is the log's
    sample ``offset``; for a file whose rates are estimated also the window boundaries ``cuts`` of
    the rows it turns into samples (:func:`plan`), the file's ``rows`` and its sampling step ``h``."""
    path: str
    part: logs.Span | None
    offset: int
    cuts: tuple | None = None
    rows: int | None = None
    h: float | None = None


def task_states(task, lay, n, cutoff=None, chunk=logs.CHUNK):
    """``(t, q, qd, qdd, tau)`` blocks of one :class:`Task` (rates from the file, or estimated window
    by window)."""
    path = task.path
    it = logs.blocks(path, lay, chunk, task.part)
    if lay.rates:
        prev_t = None
        for start, arr in it:
            _check_time(path, arr[:, 0], start, prev_t)
            prev_t = arr[-1, 0]
            yield arr[:, 0], arr[:, 1:1 + n], arr[:, 1 + 2 * n:1 + 3 * n], arr[:, 1 + 3 * n:1 + 4 * n], \
                arr[:, 1 + n:1 + 2 * n]
        return
    h = task.h
    sos, _ = filter_of(h, cutoff, path)
    L = overlap(sos)
    state = {"prev": None}

    def checked():
        for start, arr in it:
            _check_time(path, arr[:, 0], start, state["prev"], h)
            state["prev"] = arr[-1, 0]
            yield start, arr
    try:
        for win, lo, hi, f0, f1 in windows(checked(), L, task.rows, task.cuts):
            out = rates(win, lo, hi, f0, f1, sos, n)
            if len(out[0]):
                yield out
    except InputError as exc:
        if str(exc).startswith("file ends"):
            raise InputError(f"{path}: {exc} (an empty line?)") from None
        raise


def file_states(path, lay, n, cutoff=None, chunk=logs.CHUNK):
    """``(t, q, qd, qdd, tau)`` blocks of one whole file."""
    for task in tasks([path], lay, chunk, cutoff, task_rows=math.inf):
        yield from task_states(task, lay, n, cutoff, chunk)


def _check_time(path, t, start, prev, h=None):
    full = t if prev is None else np.concatenate([[prev], t])
    d = np.diff(full)
    if len(d) and np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        row = start + k + (0 if prev is None else -1) + 2
        raise InputError(f"{path} row {row}: t = {full[k + 1]:g} does not increase (previous {full[k]:g})")
    if h is not None and len(d) and np.max(np.abs(d - h)) > 0.01 * h:
        raise InputError(f"{path}: t is not uniformly sampled (steps from {d.min():g} to {d.max():g} s); "
                         f"estimating qd and qdd needs a fixed rate (or give qd_i and qdd_i columns)")


# ----------------------------------------------------------------------------
# the normal equations of files


def regressor_function(robot, B):
    """The CasADi function whose columns are ``B``'s base regressor (and the column selection)."""
    from .base_parameters import base_parameters
    from .regressor import joint_frame_function
    if B.independent == base_parameters(robot, numeric=True, exact=False).independent:
        return robot.function("base_regressor"), None
    return joint_frame_function(robot), list(B.independent)


#: how much slower CasADi's virtual machine evaluates and sums the regressor than the compiled kernel
#: (10.4 measured on the Panda and on the UR5; bench/bench_stream.py prints it)
SLOWER = "about 10 times"


def regressor_rows(robot, B):
    """The evaluator of the base regressor's non-zero columns per joint (built once per robot): the
    compiled :class:`~symkin.identification.kernel.RegressorKernel`, or without a C compiler (or with
    ``$SYMKIN_NO_KERNEL`` set) :class:`~symkin.identification.kernel.CasadiRows`."""
    import os

    def build():
        from .kernel import CasadiRows, RegressorKernel
        if not os.environ.get("SYMKIN_NO_KERNEL"):
            try:
                return RegressorKernel(robot, B)
            except (RuntimeError, OSError) as exc:
                import warnings
                reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                warnings.warn(f"{reason}: the identification regressor of {robot.name} runs in CasADi's virtual "
                              f"machine instead of the compiled SIMD kernel, {SLOWER} slower (same numbers); "
                              f"install a C compiler for the fast path", stacklevel=2)
        return CasadiRows(robot, B)
    return robot.memo.get(("identification", "regressor_rows", tuple(B.names),
                           bool(os.environ.get("SYMKIN_NO_KERNEL"))), build)


def samples_normal(robot, B, q, qd, qdd, tau) -> Normal:
    """The :class:`Normal` of states in memory (the log's sums of :mod:`.accumulate`, one stretch)."""
    from .accumulate import Accumulator
    rows = regressor_rows(robot, B)
    acc = Accumulator(rows)
    acc.feed(q, qd, qdd, tau)
    return acc.finish().normal(rows, B)


def file_part(robot, B, task, lay, cutoff=None, chunk=logs.CHUNK, progress=None):
    """The :class:`~symkin.identification.accumulate.Part` of one :class:`Task` (what a Dask task
    returns)."""
    from .accumulate import Accumulator
    acc = Accumulator(regressor_rows(robot, B), task.offset, keep_head=True)
    for t, q, qd, qdd, tau in prefetched(task_states(task, lay, robot.n, cutoff, chunk)):
        acc.feed(q, qd, qdd, tau)
        if progress is not None:
            progress.add(len(t))
    return acc.part()


def prefetched(items, depth=2):
    """``items`` (a generator) run on a thread of its own, at most ``depth`` items ahead: the next
    chunk is read and filtered while the kernel and the BLAS work on this one (both release the GIL).
    An exception of the generator is raised here, in order; leaving early stops the thread."""
    import queue
    import threading
    box, stop, done = queue.Queue(depth), threading.Event(), object()

    def put(item) -> bool:
        while not stop.is_set():
            try:
                box.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def run():
        try:
            for x in items:
                if not put((None, x)):
                    return
            put((None, done))
        except BaseException as exc:              # noqa: BLE001 -- handed to the consumer
            put((exc, None))
    thread = threading.Thread(target=run, name="symkin-read", daemon=True)
    thread.start()
    try:
        while True:
            exc, x = box.get()
            if exc is not None:
                raise exc
            if x is done:
                return
            yield x
    finally:
        stop.set()
        thread.join()


#: samples per task at least, when a large file is cut into several tasks
TASK_ROWS = 1 << 20


def tasks(files, lay, chunk=logs.CHUNK, cutoff=None, task_rows=None) -> list:
    """The :class:`Task` s of a log, in order: a file of more than ``task_rows`` samples is cut into
    tasks of at least that many -- a Parquet file with rate columns at its row groups, a CSV at line
    starts (the byte offsets from one pass over its newlines), an NPZ at rows; a file whose rates are
    estimated at the boundaries of its filter windows (:func:`plan`, steps of ``chunk`` rows), each
    task reading its windows' overlap too -- so every cut gives the samples of the uncut file, bit for
    bit. ``offset``: the log's index of the task's first sample."""
    task_rows = TASK_ROWS if task_rows is None else task_rows
    out, total = [], 0
    for f in files:
        N = logs.rows(f, exact=True, names=lay.names)
        if lay.rates:
            for part in logs.pieces(f, N, task_rows):
                out.append(Task(f, part, total + (part.start if part else 0)))
            total += N
            continue
        h, L = _step(f, lay, chunk, cutoff, N)
        cuts = plan(N, max(chunk, L))
        groups, cur = [], [cuts[0]]
        for c in cuts[1:]:
            cur.append(c)
            if c - cur[0] >= task_rows:
                groups.append(cur)
                cur = [c]
        if len(cur) > 1:
            if groups and cur[-1] - cur[0] < task_rows / 2:
                groups[-1] += cur[1:]
            else:
                groups.append(cur)
        kept = N - 2 * dt.EDGE
        for g in groups:
            a, b = max(0, g[0] - L), min(N, g[-1] + L)
            part = None if (a, b) == (0, N) else logs.span(f, a, b)
            out.append(Task(f, part, total + min(max(g[0] - dt.EDGE, 0), kept), tuple(g), N, h))
        total += kept
    return out


def _step(path, lay, chunk, cutoff, N):
    """``(h, L)``: a file's sampling step (the mean over its first ``chunk`` rows) and its filter's
    :func:`overlap`; the errors of a file too short to estimate rates."""
    need = 2 * dt.EDGE + 16
    if N < 2:
        raise InputError(f"{path}: too few samples to estimate qd and qdd (or give qd_i and qdd_i columns)")
    if N < need:
        raise InputError(f"{path}: {N} samples; estimating qd and qdd needs at least {need} "
                         f"(or give qd_i and qdd_i columns)")
    first = next(logs.blocks(path, lay, chunk), None)
    if first is None:
        raise InputError(f"{path}: no data rows")
    t0 = first[1][:min(chunk, N), 0]
    h = float(np.mean(np.diff(t0)))
    if not h > 0:
        _check_time(path, t0, 0, None)
    sos, _ = filter_of(h, cutoff, path)
    return h, overlap(sos)


class Progress:
    """``rows, rows/s, time left`` on stderr (one line rewritten in place; only on a terminal unless
    ``force``)."""

    def __init__(self, total_rows=None, total_bytes=None, force=False, stream=None):
        self.stream = stream or sys.stderr
        self.on = force or bool(getattr(self.stream, "isatty", lambda: False)())
        self.total, self.rows, self.t0, self.last = total_rows, 0, time.perf_counter(), 0.0

    def add(self, k):
        self.rows += k
        now = time.perf_counter()
        if self.on and now - self.last > 0.5:
            self.last = now
            self.show(now)

    def show(self, now=None):
        now = now or time.perf_counter()
        rate = self.rows / max(now - self.t0, 1e-9)
        left = ""
        if self.total:
            left = f", {max(self.total - self.rows, 0) / max(rate, 1e-9):.0f} s left ({100 * self.rows / self.total:.0f} %)"
        self.stream.write(f"\r{self.rows:,} rows, {rate:,.0f} rows/s{left}   ")
        self.stream.flush()

    def done(self):
        if self.on:
            self.show()
            self.stream.write("\n")
            self.stream.flush()

    @property
    def rate(self):
        return self.rows / max(time.perf_counter() - self.t0, 1e-9)


def log_normal(robot, B, files, cutoff=None, chunk=logs.CHUNK, dask=None, progress=False, friction=True,
               rotor=True) -> Normal:
    """The :class:`Normal` of a log (files already expanded): task by task (:func:`tasks`: a file, or
    row groups of a large Parquet file) here, or one Dask task each on the cluster ``dask`` (an
    address, ``local:N`` or a ``distributed.Client``); the parts are merged in log order either way
    (:func:`~symkin.identification.accumulate.merge`)."""
    from .accumulate import merge
    lay = logs.check_same(files, robot.n)
    work = tasks(files, lay, chunk, cutoff)
    if dask is None:
        total, _ = logs.size_hint(files)
        bar = Progress(total, force=progress is True)
        parts = [file_part(robot, B, task, lay, cutoff, chunk, bar) for task in work]
        bar.done()
    else:
        from .cluster import map_files
        parts = map_files(robot, B, work, lay, cutoff, chunk, dask, friction, rotor)
    rows = regressor_rows(robot, B)
    out = merge(rows, parts).normal(rows, B)
    out.files = len(files)
    return out


@dataclass
class LogInfo:
    """What a streamed identification read: ``files``, ``estimated`` (rates from positions), the
    ``cutoff`` (Hz, of the first file), ``rows_per_s`` (wall clock, reading to normal equations)."""
    files: list
    estimated: bool
    cutoff: float | None
    rows_per_s: float
    seconds: float


def identify_log(robot, patterns, method="ls", friction=True, rotor=True, standard=False, cutoff=None,
                 chunk=logs.CHUNK, dask=None, progress=False):
    """``(Fit, LogInfo)``: :func:`~symkin.identification.estimation.identify` over a log (files and
    globs: CSV, Parquet, NPZ), streamed chunk by chunk or (``dask``) on a Dask cluster."""
    from .base_parameters import base_parameters
    from .estimation import METHODS, solve
    if method not in METHODS:
        raise InputError(f"--method {method!r}: pick one of {', '.join(METHODS)}{did_you_mean(method, METHODS)}")
    if robot.free_parameters:
        names = ", ".join(map(str, robot.free_parameters))
        raise InputError(f"parameters {names} have no value; give them with --param NAME=VALUE")
    files = logs.expand(patterns)
    lay = logs.check_same(files, robot.n)
    B = base_parameters(robot, numeric=True, friction=friction, rotor=rotor, exact=False)
    t0 = time.perf_counter()
    normal = log_normal(robot, B, files, cutoff, chunk, dask, progress, friction, rotor)
    seconds = time.perf_counter() - t0
    fit = solve(robot, B, normal, method, friction, rotor, standard)
    fc = None
    if not lay.rates:
        first = next(logs.blocks(files[0], lay, 64), None)
        if first is not None and len(first[1]) >= 2:
            fc = filter_of(float(np.mean(np.diff(first[1][:, 0]))), cutoff)[1]
    return fit, LogInfo(files, not lay.rates, fc, normal.samples / max(seconds, 1e-9), seconds)
