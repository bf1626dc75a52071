"""Outputs as transactions: a folder of generated files (``symkin export``) and single files
(``derive --out``, ``draw --out``), all or nothing, one writer at a time, owned by the manifest.

A folder (:class:`FolderTransaction`)::

    with FolderTransaction(DIR, "export panda", force=False, wait=True) as tx:
        ... write and build everything in tx.staging ...
        outcome = tx.commit()

1. lock ``DIR`` (made when missing); remove the stale temporaries of killed runs; read the manifest;
2. the caller fills ``tx.staging``, a locked temporary folder next to ``DIR`` (inside it only when
   the parent is not writable or is another file system);
3. ``commit()`` decides file by file -- install a new file, replace one of its own (manifest entry
   of the same kind, same hash), keep a foreign one (``--force`` replaces it), remove its own files
   that this run does not produce -- records the new manifest (listing both hashes of every file
   it touches, so an interrupted commit stays recognisable), renames, and writes the final manifest.
   A failure while renaming puts every file back (the old versions wait as hard links).

Any exception before ``commit()`` returns leaves ``DIR`` exactly as it was (a ``DIR`` that the
transaction made is removed again).
"""
from __future__ import annotations

import contextlib
import os
import shutil
import stat
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UserError
from .locking import (TEMP_MARKER, Busy, Temporary, atomic_path, locked_folder, remove_folders,
                      remove_stale_temporaries)
from .manifest import MANIFEST, Entry, Manifest, ManifestError, file_sha256


@dataclass
class Outcome:
    """What a transaction did, by file name."""
    directory: Path
    written: list = field(default_factory=list)     # installed: new, or replacing symkin's own
    kept: list = field(default_factory=list)        # foreign files left alone (not replaced)
    removed: list = field(default_factory=list)     # own files of an earlier run that this one does not produce
    changed: list = field(default_factory=list)     # own files of an earlier run, changed since: left alone
    cleaned: list = field(default_factory=list)     # stale temporaries of killed runs, removed


def _busy(option, path):
    return UserError(f"{option} {path}: another symkin process is writing there; try again when it "
                     f"has finished (without --no-wait, symkin waits for it)")


def _waiting(path):
    import sys
    print(f"symkin: waiting for another symkin process writing {path} to finish (--no-wait: fail instead)",
          file=sys.stderr, flush=True)


def _read_manifest(directory, force, option):
    try:
        return Manifest.read(directory)
    except ManifestError as exc:
        if force:
            return Manifest(directory, existed=True)
        raise UserError(f"{option}: {exc}; move it away, or give --force to replace it") from None


def _replaceable(st) -> bool:
    """A regular file or a symbolic link (the link is replaced, never its target)."""
    return stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)


def _lstat(path):
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None


class FolderTransaction:
    """See the module docstring. ``kind`` names the writer (``"export panda"``): a run replaces
    and removes only files the manifest records under the same kind."""

    def __init__(self, directory, kind: str, *, force: bool = False, wait: bool = True, on_wait=None,
                 option: str = "--out"):
        self.directory = Path(directory)
        self.kind, self.force, self.wait, self.option = kind, force, wait, option
        self.on_wait = on_wait or (lambda: _waiting(self.directory))
        self.outcome = Outcome(self.directory)
        self._stack = None
        self._staging = None
        self._made = []
        self._committed = False

    # -------------------------------------------------------------- enter / exit

    def __enter__(self):
        d = self.directory
        refuse_link(d, self.option)
        if d.exists() and not d.is_dir():
            raise UserError(f"{self.option} {d}: exists and is not a folder")
        self._stack = contextlib.ExitStack()
        try:
            try:
                self._made = self._stack.enter_context(locked_folder(d, self.wait, self.on_wait))
            except Busy:
                raise _busy(self.option, d) from None
            self.real = d.resolve()
            self.outcome.cleaned = [p.name for p in self._remove_stale()]
            self.manifest = _read_manifest(self.real, self.force, self.option)
            self._staging = self._make_staging()
        except BaseException:
            self._finish(failed=True)
            raise
        return self

    def __exit__(self, exc_type, exc, tb):
        self._finish(failed=exc_type is not None or not self._committed)
        return False

    def _finish(self, failed):
        try:
            if self._staging is not None:
                self._staging.close()
                self._staging = None
            if failed:
                remove_folders(self._made)
        finally:
            if self._stack is not None:
                self._stack.close()
                self._stack = None

    @property
    def staging(self) -> Path:
        return self._staging.path

    def _remove_stale(self):
        return _remove_stale_of(self.real)

    def _make_staging(self):
        """A locked temporary folder next to DIR, on DIR's file system (renames must not cross one)."""
        real = self.real
        try:
            tmp = Temporary(real, folder=True)
        except PermissionError:
            tmp = None
        if tmp is not None and os.stat(tmp.path).st_dev == os.stat(real).st_dev:
            return tmp
        if tmp is not None:
            tmp.close()
        return Temporary(real / real.name, folder=True)      # DIR/.NAME.symkin-XXXXXXXX

    # -------------------------------------------------------------- commit

    def staged_files(self) -> dict:
        """``{name: sha256}`` of the regular files in the staging folder."""
        out = {}
        for name in sorted(os.listdir(self.staging)):
            if name == TEMP_MARKER:
                continue
            digest = file_sha256(self.staging / name)
            if digest is not None:
                out[name] = digest
        return out

    def commit(self) -> Outcome:
        """Install the staged files into DIR (see the module docstring)."""
        staged = self.staged_files()
        plan, final, pending = self._plan(staged)
        backup = self.staging / ".symkin-previous"
        backup.mkdir()
        done = []
        try:
            _keep(self.manifest.path, backup / MANIFEST)
            if plan:
                pending.write(atomic_path)
            for action, name in plan:
                self._apply(action, name, backup)
                done.append((action, name))
            final.write(atomic_path)
        except BaseException:
            self._roll_back(done, backup)
            raise
        self._committed = True
        self.outcome.written = sorted(n for a, n in plan if a in ("install", "replace"))
        self.outcome.removed = sorted(n for a, n in plan if a == "remove")
        return self.outcome

    def _plan(self, staged):
        m, kind, real, out = self.manifest, self.kind, self.real, self.outcome
        files = dict(m.files)
        also = {}
        plan = []
        for name, digest in staged.items():
            st = _lstat(real / name)
            if st is None:
                plan.append(("install", name))
            elif _replaceable(st) and (m.owns(name, kind) or self.force):
                plan.append(("replace", name))
                old = file_sha256(real / name)
                if old is not None and old != digest:
                    also[name] = (old,)
            else:                # foreign: replaced only with --force; a folder, device, FIFO: never
                out.kept.append(name)
                if name in files and files[name].kind == kind:
                    del files[name]
                continue
            files[name] = Entry(kind, digest)
        for name in m.of_kind(kind):
            if name in staged:
                continue
            del files[name]
            if _lstat(real / name) is None:
                continue
            if m.owns(name, kind):
                plan.append(("remove", name))
                also[name] = ()
            else:
                out.changed.append(name)
        for name in [n for n, e in files.items() if e.kind != kind]:
            if _lstat(real / name) is None:
                del files[name]                    # another writer's file, gone meanwhile
        final = Manifest(real, files, existed=True)
        pending_files = dict(files)
        for name, old in also.items():
            if name in files:
                pending_files[name] = Entry(kind, files[name].sha256, old)
            else:                                  # being removed: still recognisable meanwhile
                pending_files[name] = m.files[name]
        return plan, final, Manifest(real, pending_files, existed=True)

    def _apply(self, action, name, backup):
        dest, new = self.real / name, self.staging / name
        if action == "install":
            try:
                os.link(new, dest)                 # fails if something appeared there meanwhile
            except FileExistsError:
                raise
            except OSError:
                os.replace(new, dest)
        elif action == "replace":
            _keep(dest, backup / name)
            os.replace(new, dest)
        else:
            os.replace(dest, backup / name)

    def _roll_back(self, done, backup):
        for action, name in reversed(done):
            with contextlib.suppress(OSError):
                if action == "install":
                    os.unlink(self.real / name)
                else:
                    os.replace(backup / name, self.real / name)
        _restore(backup / MANIFEST, self.manifest.path)


def _keep(path: Path, backup: Path) -> None:
    """Keep the current ``path`` (if any) as ``backup``: a hard link (same inode, times and mode),
    else a copy."""
    if _lstat(path) is None:
        return
    try:
        os.link(path, backup)
    except OSError:
        shutil.copy2(path, backup)


def _restore(backup: Path, path: Path) -> None:
    """Put ``backup`` (from :func:`_keep`) back as ``path``; no backup: ``path`` did not exist."""
    with contextlib.suppress(OSError):
        if _lstat(backup) is not None:
            os.replace(backup, path)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(path)


def refuse_link(directory, option: str = "--out") -> None:
    """UserError when the output folder ``directory`` itself is a symbolic link: symkin writes into
    the folder named, never through a link (whoever made the link chose where the files would go),
    and does not replace the link either (not even with ``--force``: that replaces files in the folder).
    Links among the folders above it are part of the path the user gave and are followed."""
    d = Path(directory)
    st = _lstat(d)
    if st is None or not stat.S_ISLNK(st.st_mode):
        return
    try:
        to = os.readlink(d)
    except OSError:
        to = "?"
    raise UserError(f"{option} {d}: is a symbolic link (to {to}); symkin does not write through a link, "
                    f"nor replace it (--force neither): give the folder itself, or remove the link")


def check_replaceable(path, kind: str, *, force: bool = False, option: str = "--out") -> None:
    """Before the work: the UserError :func:`write_file` would raise for what is at ``path`` now (a
    folder, a device, a link or a file that is not an earlier ``kind`` output without ``force``)."""
    path = Path(os.path.abspath(path))
    st = _lstat(path)
    if st is None:
        return
    if stat.S_ISDIR(st.st_mode):
        raise UserError(f"{option} {path}: is a directory; give a file name")
    if not _replaceable(st):
        raise UserError(f"{option} {path}: exists and is not a regular file (a device, FIFO or socket); "
                        f"symkin does not replace it")
    if force:
        return
    manifest = _read_manifest(path.parent, force, option)
    if not manifest.owns(path.name, kind):
        raise UserError(f"{option} {path}: exists and is not an earlier output of `symkin {kind}` "
                        f"(see {MANIFEST}); give --force to replace it")


def write_file(path, kind: str, write, *, force: bool = False, wait: bool = True, on_wait=None,
               option: str = "--out") -> Outcome:
    """Write one output file through ``write(tmp_path)``, atomically, under the folder's lock.

    An existing ``path`` is replaced only when the folder's manifest records it as this ``kind``
    with its current content (or with ``force``); else UserError (the CLI's exit 2), naming
    ``--force``. The file keeps the mode it had.
    """
    path = Path(os.path.abspath(path))
    folder = path.parent
    outcome = Outcome(folder)
    try:
        lock = locked_folder(folder, wait, on_wait or (lambda: _waiting(path)), create=False)
        lock.__enter__()
    except Busy:
        raise _busy(option, path) from None
    try:
        outcome.cleaned = [p.name for p in remove_stale_temporaries(path) + remove_stale_temporaries(folder / MANIFEST)]
        manifest = _read_manifest(folder, force, option)
        st = _lstat(path)
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise UserError(f"{option} {path}: is a directory; give a file name")
        if st is not None and not _replaceable(st):
            raise UserError(f"{option} {path}: exists and is not a regular file (a device, FIFO or socket); "
                            f"symkin does not replace it")
        old = file_sha256(path) if st is not None else None
        if st is not None and not force and not manifest.owns(path.name, kind, old):
            raise UserError(f"{option} {path}: exists and is not an earlier output of `symkin {kind}` "
                            f"(see {MANIFEST}); give --force to replace it")
        with Temporary(path, folder=False) as tmp, Temporary(folder / MANIFEST, folder=True) as keep:
            if st is not None and stat.S_ISREG(st.st_mode):
                os.chmod(tmp.path, stat.S_IMODE(st.st_mode))
            write(str(tmp.path))
            digest = file_sha256(tmp.path)
            files = dict(manifest.files)
            files[path.name] = Entry(kind, digest)
            pending = dict(files)
            if old is not None and old != digest:
                pending[path.name] = Entry(kind, digest, (old,))
            _keep(manifest.path, keep.path / MANIFEST)
            try:
                Manifest(folder, pending, existed=True).write(atomic_path)
                os.replace(tmp.path, path)
            except BaseException:
                _restore(keep.path / MANIFEST, manifest.path)
                raise
            Manifest(folder, files, existed=True).write(atomic_path)
        outcome.written = [path.name]
        return outcome
    finally:
        lock.__exit__(None, None, None)


def clean_temporaries(directory) -> list:
    """Remove the stale temporaries that killed runs left next to (and in) ``directory``, under its
    lock (waiting for a live writer); returns their paths. ``directory`` itself is not touched."""
    directory = Path(directory)
    refuse_link(directory)
    real = directory.resolve()
    if not real.is_dir():
        return remove_stale_temporaries(real)
    with locked_folder(real, wait=True, on_wait=lambda: _waiting(directory), create=False):
        return _remove_stale_of(real)


def _remove_stale_of(real: Path) -> list:
    """The stale temporaries of a folder transaction on ``real``: staging folders next to it (or in
    it), and temporaries of its manifest."""
    return (remove_stale_temporaries(real) + remove_stale_temporaries(real / real.name)
            + remove_stale_temporaries(real / MANIFEST))
