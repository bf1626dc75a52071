"""Atomic writes: all or nothing, with the file's ordinary permissions."""
import os
import stat

import pytest

from symkin.fileio import atomic_path


def test_atomic_write_replaces_and_sets_ordinary_mode(tmp_path):
    target = tmp_path / "out.txt"
    with atomic_path(str(target)) as tmp, open(tmp, "w") as fh:
        fh.write("hello")
    assert target.read_text() == "hello"
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask
    target.chmod(0o640)
    with atomic_path(str(target)) as tmp, open(tmp, "w") as fh:
        fh.write("again")
    assert stat.S_IMODE(target.stat().st_mode) == 0o640 and target.read_text() == "again"


def test_failed_write_leaves_nothing(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(str(target)) as tmp:
            open(tmp, "w").write("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]
