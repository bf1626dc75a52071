"""NPZ logs read by row ranges, without loading whole arrays.

An ``.npz`` file is a zip archive of ``.npy`` members. :class:`NpzLog` reads each member's ``.npy``
header (shape, dtype, memory order) and then any rows ``[a, b)`` of it:

* a member *stored* uncompressed (``numpy.savez``) is memory-mapped: a range of rows is a view of
  the file, no copy until the columns are gathered;
* a *deflated* member (``numpy.savez_compressed``) is decompressed as a stream from its start to the
  rows wanted (a zip member cannot be entered in the middle): reading the file's chunks in order costs
  one pass, a Dask task that starts in the middle of a file decompresses (and drops) the rows before
  its own, keeping one chunk in memory.

Columns are named like :func:`symkin.batch.logs.header` names them: a 1-D array ``k`` is the column
``k``, a 2-D ``N x m`` array ``k`` the columns ``k_1..k_m``. Arrays of objects are refused (nothing
is unpickled), and so is any column that is not numeric.
"""
from __future__ import annotations

import struct
import zipfile

import numpy as np

from ..errors import InputError


class _Member:
    """One ``.npy`` member: its shape, dtype, order and where its data starts."""

    def __init__(self, log, info):
        from numpy.lib import format as npf
        self.info, self.name = info, info.filename[:-4]
        with log.zf.open(info) as fh:
            version = npf.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = npf.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, fortran, dtype = npf.read_array_header_2_0(fh)
            else:
                shape, fortran, dtype = npf._read_array_header(fh, version)
            self.header = fh.tell()
        self.shape, self.fortran, self.dtype = tuple(shape), bool(fortran), np.dtype(dtype)
        self.stored = info.compress_type == zipfile.ZIP_STORED
        self.path, self.log = log.path, log
        self._map, self._streams, self._rows = None, {}, None

    def columns(self) -> list:
        if len(self.shape) == 2:
            return [f"{self.name}_{i + 1}" for i in range(self.shape[1])]
        return [self.name]

    @property
    def rows(self) -> int:
        return self.shape[0] if self.shape else 0

    def check(self, column):
        if self.dtype.hasobject or self.dtype.kind not in "fiub":
            raise InputError(f"{self.path}: column {column} holds {self.dtype}, not numbers (write it as floating "
                             f"point)")
        if len(self.shape) not in (1, 2):
            raise InputError(f"{self.path}: array {self.name!r} has shape {self.shape}; a log's arrays are one "
                             f"column (N,) or N x m")

    def read(self, a, b, col=None) -> np.ndarray:
        """Rows ``[a, b)`` (of column ``col`` of a 2-D array)."""
        if b <= a:
            return np.zeros((0,), self.dtype)
        if self.stored:
            if self._map is None:
                with open(self.path, "rb") as fh:             # the local file header: its name and extra field
                    fh.seek(self.info.header_offset)
                    local = fh.read(30)
                name_len, extra_len = struct.unpack("<HH", local[26:30])
                start = self.info.header_offset + 30 + name_len + extra_len + self.header
                self._map = np.memmap(self.path, dtype=self.dtype, mode="r", offset=start, shape=self.shape,
                                      order="F" if self.fortran else "C")
            return self._map[a:b] if col is None else self._map[a:b, col]
        size = self.dtype.itemsize
        if self.fortran and len(self.shape) == 2:             # column by column, each its own stream
            return self._stream((col,), self.header + (col * self.shape[0] + a) * size, (b - a) * size, (b - a,))
        if self._rows is None or self._rows[0] != (a, b):     # the rows once for all of an array's columns
            width = int(np.prod(self.shape[1:], dtype=np.int64))
            self._rows = ((a, b), self._stream((), self.header + a * width * size, (b - a) * width * size,
                                               (b - a,) + self.shape[1:]))
        got = self._rows[1]
        return got if col is None else got[:, col]

    def _stream(self, key, at, nbytes, shape):
        fh = self._streams.get(key)
        if fh is None or fh.tell() > at:
            if fh is not None:
                fh.close()
            fh = self._streams[key] = self.log.zf.open(self.info)
        if fh.tell() < at:
            fh.seek(at)                                      # decompresses up to there
        data = fh.read(nbytes)
        if len(data) != nbytes:
            raise InputError(f"{self.path}: array {self.name!r} is shorter than its header says (a truncated file?)")
        return np.frombuffer(data, dtype=self.dtype).reshape(shape)

    def close(self):
        for fh in self._streams.values():
            fh.close()
        self._streams, self._map, self._rows = {}, None, None


class NpzLog:
    """The arrays of one ``.npz`` file, read by rows (a context manager)."""

    def __init__(self, path):
        self.path = str(path)
        try:
            self.zf = zipfile.ZipFile(self.path)
            self.members = {}
            for info in self.zf.infolist():
                if info.filename.endswith(".npy"):
                    m = _Member(self, info)
                    self.members[m.name] = m
        except (zipfile.BadZipFile, ValueError, EOFError, OSError) as exc:
            raise InputError(f"{self.path}: cannot read: not an NPZ file ({exc})") from None
        self.column_of = {}
        for m in self.members.values():
            for i, c in enumerate(m.columns()):
                self.column_of.setdefault(c, (m, i if len(m.shape) == 2 else None))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        for m in self.members.values():
            m.close()
        self.zf.close()

    def names(self) -> list:
        return [c for m in self.members.values() for c in m.columns()]

    def rows(self, names=None) -> int:
        """The rows of the arrays holding ``names`` (all of them by default); an error names two arrays
        whose lengths differ."""
        used = list(self.members.values()) if names is None else list({id(self.column_of[c][0]): self.column_of[c][0]
                                                                        for c in names}.values())
        if not used:
            return 0
        first = used[0]
        for m in used[1:]:
            if m.rows != first.rows:
                raise InputError(f"{self.path}: array {m.name!r} has {m.rows} rows, {first.name!r} {first.rows}: "
                                 f"every column of a log has one value per row")
        return first.rows

    def block(self, names, a, b) -> np.ndarray:
        """Rows ``[a, b)`` of the columns ``names`` as a ``(b - a, len(names))`` float array."""
        out = np.empty((len(names), b - a))                 # column by column, contiguous (Fortran order)
        for k, c in enumerate(names):
            m, col = self.column_of[c]
            m.check(c)
            out[k] = m.read(a, b, col)
        return out.T
