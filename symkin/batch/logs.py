"""Large logs: many files (CSV, Parquet, NPZ), read in chunks of rows with bounded memory.

A *log* is a list of files and globs (``logs/*.parquet``), expanded and sorted; each file is one
trajectory (the filter never runs across two files). Columns are named as ``identify`` reads them
(``t, q_1..q_n, tau_1..tau_n``, optionally ``qd_*``/``qdd_*``); every file must have the same
columns. Formats, by suffix:

* ``.csv``: a header row, comma-separated numbers; read in chunks (``pyarrow.csv`` when installed,
  else Python's ``csv`` module);
* ``.parquet``/``.pq``: through ``pyarrow.parquet`` in record batches of the chunk size;
* ``.npz``: NumPy arrays named like the columns (``t``, ``q_1``, ...) or 2-D ``q``, ``tau``, ``qd``,
  ``qdd`` (``N x n``) and ``t``, read by rows (:mod:`.npz`: memory-mapped when stored uncompressed,
  decompressed as a stream when deflated).

:func:`blocks` yields ``(rows, columns)`` arrays of at most ``chunk`` rows with their first row's
index, of the whole file or of a :class:`Span` of its rows (what one Dask task reads: a CSV from a byte
offset at a line start, :class:`CsvIndex`; an NPZ by row range; a Parquet file from the row groups
that hold the span); a value that is not a finite number is an :class:`~symkin.errors.InputError` naming the file,
the row (1-based data row; for a CSV also its line) and the column. A CSV's values follow the number
grammar of every other file symkin reads (urdfdom's: ASCII decimal digits, an optional sign, ``.``
and exponent, :data:`NUMBER`): ``1_0``, ``0x1F``, ``1:30``, fullwidth or
Arabic-Indic digits, ``inf``, ``nan`` and an empty cell are refused, not read as numbers (Python's
``float()`` reads ``1_0`` as 10). Parquet and NPZ columns must be numeric (a column of strings is refused).
"""
from __future__ import annotations

import bisect
import csv
import glob
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: a number as urdfdom reads one: ASCII decimal, optional sign, fraction and exponent (no ``1_0``,
#: no ``0x1F``, no fullwidth or Arabic-Indic digits, no ``inf``/``nan``); identification's CSV reader
#: (:mod:`symkin.identification.data`) reads the same grammar
NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")

SUFFIXES = (".csv", ".parquet", ".pq", ".npz")
#: rows per chunk by default
CHUNK = 16384


def expand(patterns) -> list:
    """The files of ``patterns`` (paths and globs), in order, each once; an error names a pattern that
    matches nothing or a file of an unknown kind."""
    out, seen = [], set()
    for p in patterns:
        p = str(p)
        if glob.has_magic(p):
            found = sorted(f for f in glob.glob(p) if os.path.isfile(f))
            if not found:
                raise InputError(f"{p}: no file matches")
        elif os.path.isfile(p):
            found = [p]
        else:
            raise InputError(f"{p}: no such file")
        for f in found:
            if not f.lower().endswith(SUFFIXES):
                raise InputError(f"{f}: not a log file symkin reads (.csv, .parquet, .npz)")
            key = os.path.abspath(f)
            if key not in seen:
                seen.add(key)
                out.append(f)
    return out


def require_pyarrow(what):
    """An :class:`~symkin.errors.InputError` saying how to install pyarrow, unless it imports."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise InputError(f"{what} needs pyarrow (pip install 'symkin[dask]' or pip install pyarrow)") from None


def header(path) -> list:
    """The column names of ``path``."""
    low = path.lower()
    try:
        if low.endswith(".csv"):
            with open(path, newline="", encoding="utf-8") as fh:
                first = next(csv.reader(fh), None)
            if not first:
                raise InputError(f"{path}: the file is empty (it needs a header row)")
            return [h.strip() for h in first]
        if low.endswith(".npz"):
            from .npz import NpzLog
            with NpzLog(path) as z:
                return z.names()
        require_pyarrow(f"{path}: reading Parquet")
        import pyarrow.parquet as pq
        return list(pq.ParquetFile(path).schema_arrow.names)
    except InputError:
        raise
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    except Exception as exc:                         # pyarrow's own errors (ArrowInvalid, ...)
        raise InputError(f"{path}: cannot read: {exc}") from None


def rows(path, exact=False, names=None) -> int | None:
    """The number of data rows when cheap to know (Parquet metadata, NPZ headers: of the arrays of
    the columns ``names``, or of ``t``), else ``None``; ``exact``: a CSV's too (its lines after the
    header, :class:`CsvIndex`)."""
    low = path.lower()
    if low.endswith((".parquet", ".pq")):
        import pyarrow.parquet as pq
        return int(pq.ParquetFile(path).metadata.num_rows)
    if low.endswith(".npz"):
        from .npz import NpzLog
        with NpzLog(path) as z:
            if names is None:
                names = ["t"] if "t" in z.column_of else z.names()[:1]
            return z.rows(names)
    if not exact:
        return None
    return csv_index(path).rows


class CsvIndex:
    """Where a CSV's lines start, from one pass over its bytes: the number of newlines before each
    block of :attr:`BLOCK` bytes. ``rows`` are the lines after the header (a last line without its
    newline counted); :meth:`byte_of` the offset of a data row's first byte (reading one block)."""
    BLOCK = 1 << 20

    def __init__(self, path):
        self.path, self.before, count, size, last = path, [], 0, 0, b"\n"
        with open(path, "rb") as fh:
            while True:
                block = fh.read(self.BLOCK)
                if not block:
                    break
                self.before.append(count)
                count += block.count(b"\n")
                size += len(block)
                last = block[-1:]
        self.size = size
        self.rows = max(count + (last != b"\n") - 1, 0)          # less the header

    def byte_of(self, row) -> int:
        """The offset of data row ``row`` (0-based; ``rows``: the file's end)."""
        if row >= self.rows:
            return self.size
        target = row + 1                          # the newline that ends the line before it (1-based)
        k = bisect.bisect_left(self.before, target) - 1
        with open(self.path, "rb") as fh:
            fh.seek(k * self.BLOCK)
            block = fh.read(self.BLOCK)
        at = np.flatnonzero(np.frombuffer(block, np.uint8) == 10)
        return k * self.BLOCK + int(at[target - self.before[k] - 1]) + 1


_INDEX = {}


def csv_index(path) -> CsvIndex:
    """The :class:`CsvIndex` of ``path`` (kept while the file's size and time stay the same)."""
    st = os.stat(path)
    key = (os.path.abspath(path), st.st_size, st.st_mtime_ns)
    if key not in _INDEX:
        _INDEX.clear() if len(_INDEX) > 4096 else None
        _INDEX[key] = CsvIndex(path)
    return _INDEX[key]


@dataclass(frozen=True)
class Span:
    """Data rows ``start .. stop - 1`` of a file (0-based); of a CSV also the byte offsets of the first
    row and of the row after the last (line starts, from :class:`CsvIndex`)."""
    start: int
    stop: int
    byte: int | None = None
    byte_stop: int | None = None


def span(path, start, stop) -> Span:
    """The :class:`Span` of rows ``[start, stop)`` of ``path`` (with its byte offsets for a CSV)."""
    if path.lower().endswith(".csv"):
        index = csv_index(path)
        return Span(start, stop, index.byte_of(start), index.byte_of(stop))
    return Span(start, stop)


def pieces(path, N, task_rows) -> list:
    """``path`` (``N`` rows) as :class:`Span` s of at least ``task_rows`` rows (``[None]``: the whole
    file in one piece): a Parquet file at its row groups, a CSV or NPZ anywhere (a short last piece
    joins the one before)."""
    if N <= task_rows:
        return [None]
    groups = row_groups(path)
    edges = [int(e) for e in np.cumsum(groups)] if groups else list(range(task_rows, N, task_rows)) + [N]
    runs, a = [], 0
    for e in edges:
        if e - a >= task_rows or e == N:
            runs.append((a, e))
            a = e
    if len(runs) > 1 and runs[-1][1] - runs[-1][0] < task_rows / 2 and not groups:
        runs[-2:] = [(runs[-2][0], N)]
    return [span(path, a, b) for a, b in runs] if len(runs) > 1 else [None]


@dataclass(frozen=True)
class Layout:
    """The columns a log must have: ``names`` in the order :func:`blocks` returns them."""
    names: tuple
    rates: bool             # qd, qdd given

    @property
    def width(self):
        return len(self.names)


def layout(path, n) -> Layout:
    """The columns of ``path`` for a robot with ``n`` joints (the same checks as one CSV)."""
    cols = header(path)
    col = set(cols)
    if "t" not in col:
        raise InputError(f"{path}: no column 't' (the header has {', '.join(cols[:8]) or 'nothing'}); "
                         f"identify reads t, q_1..q_{n}, tau_1..tau_{n}")

    def count(kind):
        m = 0
        while f"{kind}_{m + 1}" in col:
            m += 1
        return m
    for kind in ("q", "tau"):
        m = count(kind)
        if m != n:
            if m == 0:
                raise InputError(f"{path}: no columns {kind}_1..{kind}_{n} (identify reads t, q_1..q_{n}, "
                                 f"tau_1..tau_{n})")
            raise InputError(f"{path} has {kind}_1..{kind}_{m} ({m} joints); the robot has {n} joints")
    rates = {k: count(k) for k in ("qd", "qdd")}
    for kind, m in rates.items():
        if m not in (0, n):
            raise InputError(f"{path} has {kind}_1..{kind}_{m}; give all {n} {kind} columns or none")
    if bool(rates["qd"]) != bool(rates["qdd"]):
        raise InputError(f"{path}: give both qd_i and qdd_i columns, or neither (then both are estimated)")
    kinds = ("q", "tau") + (("qd", "qdd") if rates["qd"] else ())
    names = ("t",) + tuple(f"{k}_{i}" for k in kinds for i in range(1, n + 1))
    return Layout(names, bool(rates["qd"]))


def check_same(files, n) -> Layout:
    """The common :class:`Layout` of ``files``; an error names two files whose columns differ."""
    first = layout(files[0], n)
    cols0 = header(files[0])
    for f in files[1:]:
        lay = layout(f, n)
        if lay != first:
            cols = header(f)
            extra = sorted(set(cols) - set(cols0))[:4]
            missing = sorted(set(cols0) - set(cols))[:4]
            what = "; ".join(x for x in (f"it has {', '.join(extra)}" if extra else "",
                                         f"it lacks {', '.join(missing)}" if missing else "") if x)
            raise InputError(f"{f}: its columns differ from {files[0]}'s ({what}): every file of a log needs "
                             f"the same columns")
    return first


def row_groups(path) -> list | None:
    """The row counts of a Parquet file's row groups (``None`` for the other formats)."""
    if not path.lower().endswith((".parquet", ".pq")):
        return None
    require_pyarrow(f"{path}: reading Parquet")
    import pyarrow.parquet as pq
    meta = pq.ParquetFile(path).metadata
    return [int(meta.row_group(i).num_rows) for i in range(meta.num_row_groups)]


def blocks(path, lay: Layout, chunk=CHUNK, part: Span | None = None):
    """``(first_row, array)`` chunks of ``path``'s columns ``lay.names`` (``(rows, width)`` floats);
    ``part``: only that :class:`Span` of its rows (the first row's index is then ``part.start``)."""
    low = path.lower()
    start = 0 if part is None else part.start
    if low.endswith(".csv"):
        gen = _csv_blocks(path, lay, chunk, part)
    elif low.endswith(".npz"):
        gen = _npz_blocks(path, lay, chunk, part)
    else:
        gen = _parquet_blocks(path, lay, chunk, part)
    for arr in gen:
        # a value that is not finite makes its column's sum not finite (so does an overflow of the sum:
        # then the values themselves are looked at)
        if not np.isfinite(np.add.reduce(arr, axis=0)).all() and not np.isfinite(arr).all():
            bad = ~np.isfinite(arr)
            r, c = np.argwhere(bad)[0]
            line = f" (line {start + r + 2})" if low.endswith(".csv") else ""
            raise InputError(f"{path} row {start + r + 1}{line}, column {lay.names[c]}: {float(arr[r, c])} is not a "
                             f"finite number (remove or fill that row)")
        yield start, arr
        start += len(arr)
        _READ[0] += len(arr)
    if _READ[0] >= RELEASE_ROWS:
        _READ[0] = 0
        release_memory()


#: rows read between two :func:`release_memory` (after the file that passes them): each release
#: makes the next allocations fault their pages in again, a third of the reading's time when done
#: after every file of 50,000 rows
RELEASE_ROWS = 1 << 20
_READ = [0]


def release_memory():
    """Give the memory freed after a file back to the system (pyarrow's pool keeps it otherwise, and
    so does glibc's malloc in its arenas): the peak of a long log stays that of one file's chunk."""
    import sys
    if "pyarrow" in sys.modules:
        try:
            sys.modules["pyarrow"].default_memory_pool().release_unused()
        except AttributeError:
            pass
    try:
        import ctypes
        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _csv_blocks(path, lay, chunk, part=None):
    cols = header(path)
    idx = [cols.index(c) for c in lay.names]
    try:
        import pyarrow.csv as pc
    except ImportError:
        pc = None
    if pc is not None:
        yielded, row = False, 0
        try:
            # blocks of 1 MB: pyarrow reads ahead and holds each block as text and as strings (blocks of a
            # chunk's bytes, 11 MB for the Panda, raised the peak by 120 MB and were no faster)
            opts = pc.ReadOptions(block_size=1 << 20, use_threads=False,
                                  column_names=cols, skip_rows=1 if part is None else 0)
            conv = pc.ConvertOptions(include_columns=list(lay.names),             # as text: the grammar first
                                     column_types={c: "string" for c in lay.names})
            import pyarrow as pa
            with pa.OSFile(path) as fh:                  # native reads (a Python file would be read ahead)
                if part is not None:
                    fh.seek(part.byte)
                reader = pc.open_csv(fh, read_options=opts, convert_options=conv,
                                     parse_options=pc.ParseOptions(ignore_empty_lines=False))
                first = 0 if part is None else part.start
                left = math.inf if part is None else part.stop - part.start
                pending = []
                for batch in reader:
                    if len(batch) > left:                # the span's last rows (the reader reads on)
                        batch = batch.slice(0, left)
                    left -= len(batch)
                    arr = _stack([_arrow_numbers(path, batch.column(c), c, first + row) for c in lay.names],
                                 batch.num_rows)
                    row += len(arr)
                    pending.append(arr)
                    while sum(len(a) for a in pending) >= chunk:
                        both = np.vstack(pending)
                        yielded = True
                        yield both[:chunk]
                        pending = [both[chunk:]] if len(both) > chunk else []
                    if not left:
                        break
                if pending and sum(len(a) for a in pending):
                    yield np.vstack(pending)
            if part is not None and row != part.stop - part.start:
                raise InputError(f"{path}: rows {part.start + 1}..{part.stop} read as {row} rows (a line break "
                                 f"inside a quoted cell?); a log's CSV has one line per row")
            return
        except InputError:
            raise
        except Exception as exc:   # noqa: BLE001 -- what pyarrow cannot read (a short row, an empty line)
            if yielded:            # find the bad value line by line, or give pyarrow's reason
                for _ in _csv_python(path, lay, chunk, cols, idx, part):
                    pass
                raise InputError(f"{path}: cannot read: {exc}") from None
    yield from _csv_python(path, lay, chunk, cols, idx, part)


def _lines(path, part):
    """The text lines of ``path`` (all after the header, or those of ``part``)."""
    with open(path, "rb") as fh:
        if part is None:
            fh.readline()
            stop = None
        else:
            fh.seek(part.byte)
            stop = part.byte_stop
        while stop is None or fh.tell() < stop:
            line = fh.readline()
            if not line:
                return
            yield line.decode("utf-8")


def _csv_python(path, lay, chunk, cols, idx, part=None):
    reader = csv.reader(_lines(path, part))
    buf, line = [], 1 if part is None else part.start + 1
    for row in reader:
        line += 1
        if len(row) < len(cols):
            raise InputError(f"{path} line {line}: {len(row)} values, the header has {len(cols)} columns")
        values = []
        for c, j in zip(lay.names, idx):
            text = row[j].strip()
            if not NUMBER.fullmatch(text) or not math.isfinite(float(text)):
                raise InputError(_not_a_number(path, line - 1, c, text))
            values.append(float(text))
        buf.append(values)
        if len(buf) == chunk:
            yield np.array(buf)
            buf = []
    if buf:
        yield np.array(buf)


#: the grammar in RE2 (pyarrow's regular expressions), whitespace around the number allowed
_ARROW_NUMBER = r"^\s*" + NUMBER.pattern + r"\s*$"


def _not_a_number(path, row, column, text):
    """The message for the CSV cell ``text`` (data row ``row``, 1-based) that is not a number."""
    shown = repr(text) if len(text) <= 40 else repr(text[:40]) + "..."
    where = f"{path} row {row} (line {row + 1}), column {column}: {shown}"
    if NUMBER.fullmatch(text):                                       # 1e400
        return f"{where} is beyond the range of a double (remove or fill that row)"
    if re.fullmatch(r"[+-]?(inf|infinity|nan(\(\w*\))?)", text, re.IGNORECASE):
        return f"{where} is not a finite number (remove or fill that row)"
    return f"{where} is not a number (ASCII decimal digits, an optional sign, '.' and exponent; docs/cli.md, 'Bounds')"


def _arrow_numbers(path, column, name, first_row):
    """A pyarrow text column as floats, every cell in the grammar of :data:`NUMBER`.

    pyarrow's own parser (the fast path) refuses every text outside the grammar except the spellings
    of infinity and NaN (``inf``, ``-Infinity``, ``nan(1)``; tests/test_number_grammar.py checks
    this against the grammar), and those give values that are not finite: so a column that casts
    and is finite is in the grammar. Otherwise the first cell outside the grammar, or not finite
    (``1e400`` overflows), is named."""
    import pyarrow as pa
    import pyarrow.compute as pac
    trimmed = pac.utf8_trim_whitespace(column)
    try:
        values = pac.cast(trimmed, pa.float64()).to_numpy(zero_copy_only=False)
        bad = np.flatnonzero(~np.isfinite(values))
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        ok = pac.fill_null(pac.match_substring_regex(column, pattern=_ARROW_NUMBER), False)
        bad = np.flatnonzero(~ok.to_numpy(zero_copy_only=False))
    if len(bad):
        r = int(bad[0])
        raise InputError(_not_a_number(path, first_row + r + 1, name, (column[r].as_py() or "").strip()))
    return values


def _stack(columns, rows=None) -> np.ndarray:
    """``(rows, len(columns))`` floats in Fortran order: each column one contiguous copy (a row-major
    ``column_stack`` writes with a stride and costs as much as the reading)."""
    rows = len(columns[0]) if rows is None else rows
    out = np.empty((len(columns), rows))
    for k, c in enumerate(columns):
        out[k] = c
    return out.T


def _numeric_column(path, name, dtype):
    """InputError unless a Parquet/NPZ column holds numbers (strings would go through ``float()``)."""
    if getattr(dtype, "kind", "f") not in "fiub":
        raise InputError(f"{path}: column {name} holds {dtype}, not numbers (write it as floating point)")


def _npz_blocks(path, lay, chunk, part=None):
    from .npz import NpzLog
    with NpzLog(path) as z:
        N = z.rows(lay.names)
        a, b = (0, N) if part is None else (part.start, min(part.stop, N))
        for s in range(a, b, chunk):
            yield z.block(lay.names, s, min(s + chunk, b))


def _parquet_blocks(path, lay, chunk, part=None):
    require_pyarrow(f"{path}: reading Parquet")
    import pyarrow.parquet as pq
    try:
        f = pq.ParquetFile(path, pre_buffer=False, buffer_size=1 << 16)    # read column pages as needed
        which, row, start, stop = None, 0, 0, None
        if part is not None:                         # the row groups that hold the span
            sizes = [f.metadata.row_group(g).num_rows for g in range(f.metadata.num_row_groups)]
            ends = np.cumsum(sizes)
            which = [g for g in range(len(sizes)) if ends[g] > part.start and ends[g] - sizes[g] < part.stop]
            row = int(ends[which[0]] - sizes[which[0]]) if which else 0
            start, stop = part.start, part.stop
        for batch in f.iter_batches(batch_size=chunk, columns=list(lay.names), row_groups=which):
            cols = []
            for c in lay.names:
                a = batch.column(c).to_numpy(zero_copy_only=False)
                _numeric_column(path, c, a.dtype)
                cols.append(a)
            arr = _stack(cols, batch.num_rows)
            lo, hi = max(start - row, 0), len(arr) if stop is None else min(stop - row, len(arr))
            row += len(arr)
            if hi > lo:
                yield arr[lo:hi] if (lo, hi) != (0, len(arr)) else arr
    except InputError:
        raise
    except Exception as exc:                         # noqa: BLE001 -- pyarrow's errors
        raise InputError(f"{path}: cannot read: {exc}") from None


def size_hint(files) -> tuple:
    """``(rows, None)`` when every file's row count is known, else ``(None, total bytes)`` (for the
    progress estimate)."""
    counts = [rows(f) for f in files]
    if all(c is not None for c in counts):
        return sum(counts), None
    return None, sum(os.path.getsize(f) for f in files)
