"""``.symkin-manifest.json``: the record of the files symkin wrote in one folder, and the only thing
that says whether a file there is symkin's.

::

    {"format": "symkin-manifest/1",
     "files": {"panda.c": {"kind": "export panda", "sha256": "9f2c..."},
               "eqs.md":  {"kind": "derive", "sha256": "41aa..."}}}

A file counts as symkin's output of a ``kind`` (``export NAME``, ``derive``, ``draw``) only when
its entry has that kind and the file (a regular file, not a link) still has that content hash.
Anything else in the folder -- a file that is not listed, a listed file that was changed since,
a file with symkin's header line, a name in a README -- is foreign. During a commit an entry may
also list the hash the file had before (``"also": [...]``), so that an interrupted commit leaves
both versions recognisable.
"""
from __future__ import annotations

import hashlib
import json
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

MANIFEST = ".symkin-manifest.json"
FORMAT = "symkin-manifest/1"
#: a manifest symkin writes lists file names and hashes; anything larger is not one of its own
MAX_MANIFEST_BYTES = 16 << 20


class ManifestError(ValueError):
    """The folder holds a ``.symkin-manifest.json`` that is not one symkin wrote."""


@dataclass(frozen=True)
class Entry:
    kind: str
    sha256: str
    also: tuple = ()

    def matches(self, digest: str | None) -> bool:
        return digest is not None and (digest == self.sha256 or digest in self.also)

    def as_json(self) -> dict:
        out = {"kind": self.kind, "sha256": self.sha256}
        if self.also:
            out["also"] = list(self.also)
        return out


def file_sha256(path) -> str | None:
    """The sha256 of a regular file's bytes (symbolic links are not followed); None for anything else."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    if not stat.S_ISREG(st.st_mode):
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def text_sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def plain_name(name) -> bool:
    """A file name directly inside the folder: no separator, not ``.``/``..``, not the manifest."""
    return (isinstance(name, str) and name not in ("", ".", "..", MANIFEST) and "/" not in name
            and "\\" not in name and "\0" not in name)


@dataclass
class Manifest:
    directory: Path
    files: dict = field(default_factory=dict)     # name -> Entry
    existed: bool = False

    @property
    def path(self) -> Path:
        return self.directory / MANIFEST

    @classmethod
    def read(cls, directory) -> "Manifest":
        """The manifest of ``directory`` (empty when there is none); ManifestError when the file
        there is not a symkin manifest (another format, a link, not JSON)."""
        directory = Path(directory)
        path = directory / MANIFEST
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            return cls(directory)
        if not stat.S_ISREG(st.st_mode):
            raise ManifestError(f"{path} is not a regular file")
        if st.st_size > MAX_MANIFEST_BYTES:
            raise ManifestError(f"{path} is not a symkin manifest (larger than {MAX_MANIFEST_BYTES >> 20} MB)")
        try:
            data = json.loads(path.read_bytes().decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError) as exc:
            what = "nested too deeply" if isinstance(exc, RecursionError) else " ".join(str(exc).split())[:120]
            raise ManifestError(f"{path} is not a symkin manifest ({what})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("files"), dict):
            raise ManifestError(f"{path} is not a symkin manifest (no \"format\": \"{FORMAT}\")")
        files = {}
        for name, e in data["files"].items():
            if not plain_name(name) or not isinstance(e, dict):
                continue                     # never act on a path outside the folder
            kind, digest, also = e.get("kind"), e.get("sha256"), e.get("also", [])
            if isinstance(kind, str) and isinstance(digest, str) and isinstance(also, list):
                files[name] = Entry(kind, digest, tuple(a for a in also if isinstance(a, str)))
        return cls(directory, files, existed=True)

    def owns(self, name: str, kind: str, digest: str | None = None) -> bool:
        """True when ``name`` is a regular file holding what symkin wrote there as ``kind``."""
        e = self.files.get(name)
        if e is None or e.kind != kind:
            return False
        return e.matches(file_sha256(self.directory / name) if digest is None else digest)

    def of_kind(self, kind: str) -> list:
        return sorted(n for n, e in self.files.items() if e.kind == kind)

    def text(self) -> str:
        files = {n: self.files[n].as_json() for n in sorted(self.files)}
        return json.dumps({"format": FORMAT, "files": files}, indent=1, sort_keys=True) + "\n"

    def write(self, temporary) -> None:
        """Replace the manifest atomically (``temporary(target)`` gives a temporary path next to it)."""
        if not self.files:
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass
            return
        with temporary(self.path) as tmp:
            with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
                fh.write(self.text())
