"""Every command that writes a file (``--out``, ``--plot``) goes through the output layer: a symbolic link
at the target is never followed, a file symkin did not write is never replaced without ``--force``, a
read-only folder and a full disk are one ``error:`` line with nothing left behind.

The read-only folder and the full disk are real file systems (a tmpfs mounted read-only, and a tmpfs
filled to the last byte) when the tests run as root where mounting works; elsewhere the full disk is
simulated (every write in the process fails with ENOSPC) and the read-only case is skipped.
Before this change ``plan --out`` wrote through the link (``open(path, "w")``), and ``plan``, ``excite``
and ``identify`` replaced foreign files; ``export --out LINK`` wrote into the folder the link points to."""
from __future__ import annotations

import contextlib
import errno
import os
import subprocess

import numpy as np
import pytest

import symkin
from helpers import run
from symkin.identification import data as dt

PLAN = ["plan", "planar2r", "--from", "0,0", "--to", "0.5,0.5", "--intervals", "8", "--backend", "casadi", "--quiet"]
EXCITE = ["excite", "planar2r", "--harmonics", "1", "--period", "2", "--rate", "20", "--starts", "1"]

#: (name, argv before the output option, option, file name); "DATA" is the identify CSV
WRITERS = [
    ("derive", ["derive", "planar2r", "--fk", "--quiet"], "--out", "eqs.md"),
    ("draw", ["draw", "planar2r", "--q", "0.1,0.2"], "--out", "arm.png"),
    ("excite", EXCITE, "--out", "traj.csv"),
    ("plan --out", PLAN, "--out", "traj.csv"),
    ("plan --plot", PLAN, "--plot", "traj.png"),
    ("identify --out", ["identify", "planar2r", "DATA"], "--out", "model.yaml"),
    ("identify --plot", ["identify", "planar2r", "DATA"], "--plot", "fit.png"),
    ("eval --input", ["eval", "planar2r", "tau", "--input", "DATA"], "--out", "values.csv"),
]
IDS = [w[0] for w in WRITERS]


@pytest.fixture(scope="module")
def data_csv(tmp_path_factory):
    """planar2r's own torques along a smooth motion (enough to identify its base parameters)."""
    robot = symkin.load("planar2r")
    t = np.linspace(0, 4, 120)
    w = np.array([1.3, 2.1])
    q = np.stack([0.8 * np.sin(w[0] * t), 0.6 * np.sin(w[1] * t + 0.4)], axis=1)
    qd = np.stack([0.8 * w[0] * np.cos(w[0] * t), 0.6 * w[1] * np.cos(w[1] * t + 0.4)], axis=1)
    qdd = -q * w ** 2
    tau = robot.numeric("tau")
    T = np.array([tau(*x) for x in zip(q, qd, qdd)])
    path = tmp_path_factory.mktemp("ident") / "data.csv"
    dt.write_csv(path, t, {"q": q, "qd": qd, "qdd": qdd, "tau": T})
    return str(path)


def one_error(err):
    """Exactly one ``error:`` line, no traceback, no internal error (plan's status line may precede it)."""
    errors = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and "Traceback" not in err and "internal error" not in err, err
    assert all(line.startswith(("error: ", "plan: ")) for line in err.splitlines()), err
    return errors[0]


def _argv(writer, data_csv, target, force=False):
    _, head, option, _ = writer
    return [data_csv if a == "DATA" else a for a in head] + [option, str(target)] + (["--force"] if force else [])


def _snapshot(folder):
    return {p.name: (p.is_symlink(), p.read_bytes() if p.is_file() and not p.is_symlink() else os.readlink(p)
                     if p.is_symlink() else None) for p in folder.iterdir()}


@pytest.mark.parametrize("writer", WRITERS, ids=IDS)
def test_a_link_at_the_target_is_never_followed(writer, data_csv, tmp_path, capsys):
    outside = tmp_path / "outside"
    outside.mkdir()
    precious = outside / "precious.txt"
    precious.write_bytes(b"measured data\n")
    folder = tmp_path / "out"
    folder.mkdir()
    target = folder / writer[3]
    target.symlink_to(precious)
    rc, out, err = run(capsys, *_argv(writer, data_csv, target))
    assert rc == 2 and "--force" in one_error(err)
    assert precious.read_bytes() == b"measured data\n" and target.is_symlink()
    assert sorted(os.listdir(outside)) == ["precious.txt"] and sorted(os.listdir(folder)) == [writer[3]]


@pytest.mark.parametrize("writer", WRITERS, ids=IDS)
def test_a_foreign_file_is_kept_byte_identical(writer, data_csv, tmp_path, capsys):
    target = tmp_path / writer[3]
    target.write_bytes(b"t,q_1\n0,1\n")
    rc, out, err = run(capsys, *_argv(writer, data_csv, target))
    assert rc == 2 and "--force" in one_error(err)
    assert target.read_bytes() == b"t,q_1\n0,1\n" and sorted(os.listdir(tmp_path)) == [writer[3]]


def test_force_replaces_the_link_not_its_target_and_a_rerun_replaces_its_own(data_csv, tmp_path, capsys):
    precious = tmp_path / "precious.csv"
    precious.write_bytes(b"measured\n")
    target = tmp_path / "traj.csv"
    target.symlink_to(precious)
    rc, out, err = run(capsys, *EXCITE, "--out", str(target), "--force")
    assert rc == 0, err
    assert precious.read_bytes() == b"measured\n" and not target.is_symlink()
    assert target.read_text().startswith("t,q_1,q_2")
    rc, out, err = run(capsys, *EXCITE, "--out", str(target))                  # its own output now
    assert rc == 0, err


# ------------------------------------------------------------------ real file systems (root), or a simulation


def _mount(folder, options):
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True,
                           timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


def _umount(folder):
    subprocess.run(["umount", "-l", str(folder)], capture_output=True, timeout=20)


@contextlib.contextmanager
def _full_disk(tmp_path, monkeypatch):
    """A folder on a file system with no free byte: a filled tmpfs, else every write fails with ENOSPC."""
    folder = tmp_path / "full"
    folder.mkdir()
    if os.geteuid() == 0 and _mount(folder, "size=256k,mode=0777"):
        try:
            fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
            with contextlib.suppress(OSError):
                while True:
                    os.write(fd, b"\0" * 4096)
            with contextlib.suppress(OSError):
                while True:
                    os.write(fd, b"\0")
            os.close(fd)
            yield folder, "real"
        finally:
            _umount(folder)
        return
    import builtins
    real_open = builtins.open

    class Full:
        def __init__(self, fh):
            self._fh = fh

        def write(self, *a, **k):
            raise OSError(errno.ENOSPC, "No space left on device")

        def __getattr__(self, name):
            return getattr(self._fh, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self._fh.close()

    def full_open(file, mode="r", *a, **k):
        fh = real_open(file, mode, *a, **k)
        inside = str(os.path.abspath(os.fsdecode(file))).startswith(str(folder)) if isinstance(file, (str, os.PathLike)) else False
        return Full(fh) if inside and any(c in mode for c in "wax+") else fh
    monkeypatch.setattr(builtins, "open", full_open)
    import matplotlib.figure
    real_savefig = matplotlib.figure.Figure.savefig

    def full_savefig(self, fname, *a, **k):
        if str(os.path.abspath(fname)).startswith(str(folder)):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_savefig(self, fname, *a, **k)
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", full_savefig)
    yield folder, "simulated"


@pytest.mark.parametrize("writer", WRITERS, ids=IDS)
def test_a_full_disk_is_one_error_line_and_nothing_is_left(writer, data_csv, tmp_path, capsys, monkeypatch):
    with _full_disk(tmp_path, monkeypatch) as (folder, how):
        before = _snapshot(folder)
        rc, out, err = run(capsys, *_argv(writer, data_csv, folder / writer[3]))
        after = _snapshot(folder)
    assert rc == 2 and "cannot write" in one_error(err), (how, err)
    assert after == before, how


@pytest.fixture(scope="module")
def read_only(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ro")
    if os.geteuid() != 0:
        os.chmod(folder, 0o555)
        yield folder
        os.chmod(folder, 0o755)
        return
    if not (_mount(folder, "size=64k") and subprocess.run(["mount", "-o", "remount,ro", str(folder)],
                                                          capture_output=True).returncode == 0):
        pytest.skip("root cannot mount a read-only tmpfs here")
    yield folder
    _umount(folder)


@pytest.mark.parametrize("writer", WRITERS, ids=IDS)
def test_a_read_only_folder_is_one_error_line(writer, data_csv, read_only, capsys):
    rc, out, err = run(capsys, *_argv(writer, data_csv, read_only / writer[3]))
    assert rc == 2 and "not writable" in one_error(err)
    assert os.listdir(read_only) == []


# ------------------------------------------------------------------ export --out DIR: a link at the folder

EXPORT = ["export", "planar2r", "--no-build", "--target", "python", "--functions", "fk"]


@pytest.mark.parametrize("force", [False, True], ids=["", "force"])
@pytest.mark.parametrize("dangling", [False, True], ids=["to-a-folder", "dangling"])
def test_export_into_a_link_is_refused_and_writes_nothing(tmp_path, capsys, dangling, force):
    """``export --out LINK``: one error line, with or without --force; the folder the link points to
    (with a file of the user's) and the link stay as they were, and nothing is left next to the link."""
    outside = tmp_path / "outside"
    if not dangling:
        outside.mkdir()
        (outside / "planar2r.py").write_bytes(b"# the user's own\n")
    here = tmp_path / "here"
    here.mkdir()
    link = here / "gen"
    link.symlink_to(outside)
    rc, out, err = run(capsys, *EXPORT, "--out", str(link), *(["--force"] if force else []))
    assert rc == 2 and "symbolic link" in one_error(err) and str(link) in err
    assert link.is_symlink() and os.readlink(link) == str(outside) and os.listdir(here) == ["gen"]
    if dangling:
        assert not outside.exists()
    else:
        assert os.listdir(outside) == ["planar2r.py"] and (outside / "planar2r.py").read_bytes() == b"# the user's own\n"
    rc, out, err = run(capsys, "export", "planar2r", "--out", str(link), "--clean")
    assert rc == 2 and "symbolic link" in one_error(err) and os.listdir(here) == ["gen"]


def test_export_below_a_linked_parent_folder_writes_where_the_path_leads(tmp_path, capsys):
    """A link among the folders above ``--out`` is the user's path (macOS's /tmp): followed. A foreign
    file in the folder is kept byte-identical (replaced with --force only); no temporaries are left
    beside the folder or the link, and the link stays a link."""
    real = tmp_path / "real"
    (real / "gen").mkdir(parents=True)
    (real / "gen" / "planar2r.py").write_bytes(b"# the user's own\n")
    (tmp_path / "via").symlink_to(real)
    target = tmp_path / "via" / "gen"
    rc, out, err = run(capsys, *EXPORT, "--out", str(target))
    assert rc == 0 and "planar2r.py" in err and "--force" in err, err
    assert (real / "gen" / "planar2r.py").read_bytes() == b"# the user's own\n"
    assert {".symkin-manifest.json", "planar2r.c", "planar2r.py"} <= set(os.listdir(real / "gen"))
    assert (tmp_path / "via").is_symlink() and sorted(os.listdir(tmp_path)) == ["real", "via"]
    assert sorted(os.listdir(real)) == ["gen"]
    rc, out, err = run(capsys, *EXPORT, "--out", str(target), "--force")
    assert rc == 0, err
    assert (real / "gen" / "planar2r.py").read_bytes() != b"# the user's own\n" and sorted(os.listdir(real)) == ["gen"]
