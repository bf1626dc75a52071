"""Large logs: many files (CSV, Parquet, NPZ), read in chunks of rows with bounded memory.

A *log* is a list of files and globs (``logs/*.parquet``), expanded and sorted; each file is one
trajectory (the filter never runs across two files). Columns are named as ``identify`` reads them
(``t, q_1..q_n, tau_1..tau_n``, optionally ``qd_*``/``qdd_*``); every file must have the same
columns. Formats, by suffix:

* ``.csv``: a header row, comma-separated numbers; read in chunks (``pyarrow.csv`` when installed,
  else Python's ``csv`` module);
* ``.parquet``/``.pq``: through ``pyarrow.parquet`` in record batches of the chunk size;
* ``.npz``: NumPy arrays named like the columns (``t``, ``q_1``, ...) or 2-D ``q``, ``tau``, ``qd``,
  ``qdd`` (``N x n``) and ``t``; an NPZ file is read whole (zip members cannot be read in part), so
  split a large NPZ log into files.

:func:`blocks` yields ``(rows, columns)`` arrays of at most ``chunk`` rows with their first row's
index; a value that is not a finite number is an :class:`~symkin.errors.InputError` naming the file,
the row (1-based data row; for a CSV also its line) and the column. A CSV's values follow the number
grammar of every other file symkin reads (urdfdom's: ASCII decimal digits, an optional sign, ``.``
and exponent, :data:`symkin.identification.data.NUMBER`): ``1_0``, ``0x1F``, ``1:30``, fullwidth or
Arabic-Indic digits, ``inf``, ``nan`` and an empty cell are refused, not read as numbers (Python's
``float()`` reads ``1_0`` as 10). Parquet and NPZ columns must be numeric (a column of strings is refused).
"""
from __future__ import annotations

import csv
import glob
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .identification.data import NUMBER

SUFFIXES = (".csv", ".parquet", ".pq", ".npz")
#: rows per chunk by default
CHUNK = 65536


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
            with np.load(path) as z:
                names = []
                for k in z.files:
                    a = z[k]
                    names += [k] if a.ndim == 1 else [f"{k}_{i + 1}" for i in range(a.shape[1])]
                return names
        require_pyarrow(f"{path}: reading Parquet")
        import pyarrow.parquet as pq
        return list(pq.ParquetFile(path).schema_arrow.names)
    except InputError:
        raise
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    except Exception as exc:                         # pyarrow's own errors (ArrowInvalid, ...)
        raise InputError(f"{path}: cannot read: {exc}") from None


def rows(path) -> int | None:
    """The number of data rows when cheap to know (Parquet metadata, NPZ), else ``None``."""
    low = path.lower()
    if low.endswith((".parquet", ".pq")):
        import pyarrow.parquet as pq
        return int(pq.ParquetFile(path).metadata.num_rows)
    if low.endswith(".npz"):
        with np.load(path) as z:
            return int(len(z[z.files[0]]))
    return None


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


def blocks(path, lay: Layout, chunk=CHUNK):
    """``(first_row, array)`` chunks of ``path``'s columns ``lay.names`` (``(rows, width)`` floats)."""
    low = path.lower()
    if low.endswith(".csv"):
        gen = _csv_blocks(path, lay, chunk)
    elif low.endswith(".npz"):
        gen = _npz_blocks(path, lay, chunk)
    else:
        gen = _parquet_blocks(path, lay, chunk)
    start = 0
    for arr in gen:
        bad = ~np.isfinite(arr)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            line = f" (line {start + r + 2})" if low.endswith(".csv") else ""
            raise InputError(f"{path} row {start + r + 1}{line}, column {lay.names[c]}: {float(arr[r, c])} is not a "
                             f"finite number (remove or fill that row)")
        yield start, arr
        start += len(arr)


def _csv_blocks(path, lay, chunk):
    cols = header(path)
    idx = [cols.index(c) for c in lay.names]
    try:
        import pyarrow.csv as pc
    except ImportError:
        pc = None
    if pc is not None:
        yielded = False
        try:
            opts = pc.ReadOptions(block_size=max(1 << 20, chunk * 24 * lay.width))
            conv = pc.ConvertOptions(include_columns=list(lay.names),             # as text: the grammar first
                                     column_types={c: "string" for c in lay.names})
            reader = pc.open_csv(path, read_options=opts, convert_options=conv)
            pending, row = [], 0
            for batch in reader:
                arr = np.column_stack([_arrow_numbers(path, batch.column(c), c, row) for c in lay.names])
                row += len(arr)
                pending.append(arr)
                while sum(len(a) for a in pending) >= chunk:
                    both = np.vstack(pending)
                    yielded = True
                    yield both[:chunk]
                    pending = [both[chunk:]] if len(both) > chunk else []
            if pending and sum(len(a) for a in pending):
                yield np.vstack(pending)
            return
        except InputError:
            raise
        except Exception as exc:   # noqa: BLE001 -- what pyarrow cannot read (a spaced header, a short row)
            if yielded:            # find the bad value line by line, or give pyarrow's reason
                for _ in _csv_python(path, lay, chunk, cols, idx):
                    pass
                raise InputError(f"{path}: cannot read: {exc}") from None
    yield from _csv_python(path, lay, chunk, cols, idx)


def _csv_python(path, lay, chunk, cols, idx):
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        next(reader)
        buf, line = [], 1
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


def _numeric_column(path, name, dtype):
    """InputError unless a Parquet/NPZ column holds numbers (strings would go through ``float()``)."""
    if getattr(dtype, "kind", "f") not in "fiub":
        raise InputError(f"{path}: column {name} holds {dtype}, not numbers (write it as floating point)")


def _npz_blocks(path, lay, chunk):
    with np.load(path) as z:
        cols = []
        for name in lay.names:
            a = z[name] if name in z.files else z[name.rsplit("_", 1)[0]]
            _numeric_column(path, name, a.dtype)
            if name in z.files:
                cols.append(np.asarray(a, float).reshape(-1))
            else:
                cols.append(np.asarray(a, float)[:, int(name.rsplit("_", 1)[1]) - 1])
    data = np.column_stack(cols)
    for s in range(0, len(data), chunk):
        yield data[s:s + chunk]


def _parquet_blocks(path, lay, chunk):
    require_pyarrow(f"{path}: reading Parquet")
    import pyarrow.parquet as pq
    try:
        f = pq.ParquetFile(path)
        for batch in f.iter_batches(batch_size=chunk, columns=list(lay.names)):
            cols = []
            for c in lay.names:
                a = batch.column(c).to_numpy(zero_copy_only=False)
                _numeric_column(path, c, a.dtype)
                cols.append(a.astype(float, copy=False))
            yield np.column_stack(cols)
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
