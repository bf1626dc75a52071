"""Exclusive folder locks, and the temporaries symkin writes next to its outputs.

* :func:`locked_folder` -- ``flock(LOCK_EX)`` on the folder itself (no lock file is left behind;
  where a file system refuses locks on folders, on ``FOLDER/.symkin-lock`` instead). Locks
  belong to the open file, so they also exclude two threads of one process, and they vanish when
  the process dies: a killed symkin never leaves a folder locked.
* Temporaries are named ``.TARGET.symkin-XXXXXXXX`` (a folder) or ``.TARGET.symkin-XXXXXXXX.tmp``
  (a file), next to ``TARGET``, and stay locked by the process writing them. A temporary whose lock
  can be taken belongs to a process that died (SIGKILL, power loss):
  :func:`remove_stale_temporaries` deletes those, and only those.
"""
from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import stat
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locking
    fcntl = None

LOCK_FILE = ".symkin-lock"
#: inside a temporary folder: says it is one of symkin's
TEMP_MARKER = ".symkin-temporary"


class Busy(Exception):
    """Another process holds the lock and the caller asked not to wait."""


def _flock(fd: int, wait: bool) -> None:
    if fcntl is None:  # pragma: no cover
        return
    fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))


def _try_flock(fd: int, tolerate: bool = False) -> bool:
    """Lock without waiting: False when another process holds it. With ``tolerate``, a file system
    that cannot lock (some network ones, for folders) counts as unlocked: the callers that ask for
    it (temporaries) hold the lock of the folder they are for."""
    try:
        _flock(fd, wait=False)
    except BlockingIOError:
        return False
    except OSError as exc:
        if not tolerate or exc.errno not in _NO_FOLDER_LOCKS:
            raise
    return True


def _same_file(fd: int, path: Path) -> bool:
    try:
        return os.path.samestat(os.fstat(fd), os.stat(path))
    except OSError:
        return False


def _open_locked(path: Path, open_fd, wait: bool, on_wait) -> int:
    """Open ``path`` (``open_fd(path) -> fd``) and lock it; None when it vanished while waiting."""
    fd = open_fd(path)
    try:
        if not _try_flock(fd):
            if not wait:
                raise Busy(str(path))
            if on_wait is not None:
                on_wait()
            _flock(fd, wait=True)
        if not _same_file(fd, path):      # removed (a failed export that had created it) meanwhile
            os.close(fd)
            return None
        return fd
    except BaseException:
        os.close(fd)
        raise


def _folder_fd(path: Path) -> int:
    return os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))


def _lock_file_fd(path: Path) -> int:
    return os.open(path, os.O_RDWR | os.O_CREAT, 0o666)


#: errors of flock() on a folder where the file system does not lock folders (some network ones)
_NO_FOLDER_LOCKS = (errno.ENOLCK, errno.EBADF, errno.EINVAL, errno.EOPNOTSUPP)


@contextlib.contextmanager
def locked_folder(path, wait: bool = True, on_wait=None, create: bool = True):
    """``with locked_folder(DIR) as created:`` -- hold the exclusive lock of ``DIR`` (made, with
    its parents, when missing and ``create``; ``created`` lists the folders made, outermost first).
    Busy when another process holds it and ``wait`` is false; ``on_wait()`` is called once before
    blocking."""
    path = Path(path)
    while True:
        created = _make_folders(path) if create else []
        try:
            fd = _open_locked(path, _folder_fd, wait, on_wait)
        except OSError as exc:
            if isinstance(exc, BlockingIOError) or exc.errno not in _NO_FOLDER_LOCKS:
                raise
            fd = _open_locked(path / LOCK_FILE, _lock_file_fd, wait, on_wait)   # folders cannot be locked here
        if fd is not None:
            break
        on_wait = None
    try:
        yield created
    finally:
        os.close(fd)


def _make_folders(path: Path) -> list:
    missing = []
    p = path
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    made = []
    for p in reversed(missing):
        try:
            p.mkdir()
            made.append(p)
        except FileExistsError:
            pass
    return made


def remove_folders(made: list) -> None:
    """Remove the folders :func:`locked_folder` made (innermost first), where they are still empty."""
    for p in reversed(made):
        with contextlib.suppress(OSError):
            p.rmdir()


# ---------------------------------------------------------------------------- temporaries


def _temp_pattern(target: Path) -> re.Pattern:
    return re.compile(r"\." + re.escape(target.name) + r"\.symkin-[0-9a-f]{8}(\.tmp)?\Z")


def _temp_name(target: Path, folder: bool) -> Path:
    return target.parent / f".{target.name}.symkin-{secrets.token_hex(4)}{'' if folder else '.tmp'}"


class Temporary:
    """A locked temporary next to ``target``: ``.path``; ``.close()`` removes what is left of it."""

    def __init__(self, target, folder: bool):
        target = Path(target)
        for _ in range(100):
            path = _temp_name(target, folder)
            try:
                if folder:
                    os.mkdir(path, 0o700)
                    fd = _folder_fd(path)
                else:
                    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o666)
                break
            except FileExistsError:
                continue
        else:  # pragma: no cover
            raise FileExistsError(f"cannot make a temporary next to {target}")
        self.path, self.folder, self._fd = path, folder, fd
        try:
            _try_flock(fd, tolerate=True)       # new: nobody else can hold it
            if folder:
                with open(path / TEMP_MARKER, "w", encoding="utf-8") as fh:
                    fh.write(f"symkin temporary for {target.name}, process {os.getpid()}\n")
        except BaseException:
            self.close()
            raise

    def close(self):
        if self._fd is None:
            return
        try:
            if self.folder:
                shutil.rmtree(self.path, ignore_errors=True)
            else:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(self.path)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def remove_stale_temporaries(target) -> list:
    """Delete the temporaries of ``target`` left by processes that died; returns their paths."""
    target = Path(target)
    pattern = _temp_pattern(target)
    removed = []
    try:
        names = os.listdir(target.parent)
    except OSError:
        return removed
    for name in sorted(names):
        if not pattern.match(name):
            continue
        path = target.parent / name
        try:
            st = os.lstat(path)
            if stat.S_ISDIR(st.st_mode):
                fd = _folder_fd(path)
            elif stat.S_ISREG(st.st_mode) and name.endswith(".tmp"):
                fd = os.open(path, os.O_RDONLY)
            else:
                continue
        except OSError:
            continue
        try:
            if not _try_flock(fd, tolerate=True) or not _same_file(fd, path):
                continue                         # alive: its process still holds it
            if stat.S_ISDIR(st.st_mode):
                entries = os.listdir(path)
                if entries and TEMP_MARKER not in entries:
                    continue                     # not one of symkin's
                shutil.rmtree(path, ignore_errors=True)
            else:
                os.unlink(path)
            removed.append(path)
        except OSError:
            continue
        finally:
            os.close(fd)
    return removed


@contextlib.contextmanager
def atomic_path(path, suffix: str = ".tmp"):
    """Yield a temporary path next to ``path``; on success it replaces ``path`` in one rename (the
    file keeps the mode ``path`` had, a new one gets the ordinary mode), on failure it is removed.
    ``suffix`` is accepted for compatibility (temporaries end in ``.tmp``)."""
    path = Path(path)
    with Temporary(path, folder=False) as tmp:
        with contextlib.suppress(OSError):
            os.chmod(tmp.path, stat.S_IMODE(os.stat(path).st_mode))
        yield str(tmp.path)
        os.replace(tmp.path, path)
