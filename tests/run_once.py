"""Built once per test run, whatever the number of pytest-xdist workers.

A session fixture is made once per *worker* process; an expensive artefact (a derived document, an
export) that several test files read would be made once on each worker. :func:`once` makes it once per
run instead: the first worker that asks builds it into a folder under the run's shared base temporary
directory while holding a lock; the others wait for the lock and read the finished folder.
"""
from __future__ import annotations

import fcntl
import os
import shutil
from pathlib import Path


def run_folder(tmp_path_factory) -> Path:
    """The folder every worker of this run shares (the basetemp itself without xdist)."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent                          # .../pytest-N/ holds popen-gw0, popen-gw1, ...
    folder = base / "shared-artefacts"
    folder.mkdir(exist_ok=True)
    return folder


def once(tmp_path_factory, key: str, build) -> Path:
    """``build(folder)`` run once per test run for ``key`` (a file-name-safe string); returns the folder.

    ``build`` writes only into ``folder``. If it raises, the folder is removed and the error propagates
    (a later caller tries again)."""
    root = run_folder(tmp_path_factory)
    folder = root / key
    done = root / f"{key}.done"
    with open(root / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if not done.exists():
                shutil.rmtree(folder, ignore_errors=True)
                folder.mkdir()
                try:
                    build(folder)
                except BaseException:
                    shutil.rmtree(folder, ignore_errors=True)
                    raise
                done.touch()
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return folder
