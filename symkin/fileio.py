"""Writing files atomically: a temporary file next to the target, renamed into place on success,
so an interrupted or failed write never leaves a half-written output."""
from __future__ import annotations

import contextlib
import os
import tempfile


@contextlib.contextmanager
def atomic_path(path: str, suffix: str = ".tmp"):
    """Yield a temporary path in the target's directory; on success it replaces ``path``."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".symkin-", suffix=suffix, dir=directory)
    os.close(fd)
    os.chmod(tmp, _mode_for(path))    # mkstemp makes 0600; give the file its ordinary mode
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _mode_for(path: str) -> int:
    """The mode an ordinary new file gets (0666 less the umask), or the existing file's mode."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask
