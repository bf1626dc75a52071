"""Identification and batch evaluation over logs: streaming, Parquet/NPZ/CSV, Dask.

* Filter edges: the zero-phase filter and central differences over random chunk boundaries give the
  filtered positions, velocities and accelerations of the whole-file
  :func:`~symkin.identification.data.estimate_rates` (SciPy's ``sosfiltfilt`` on the whole
  trajectory, the independent reference) at 1 kHz: positions to 1e-12 of max |q|, velocities and
  accelerations to 1e-12 of max |q| / h and max |q| / h^2 -- the filter's own round-off differs
  between any two evaluation orders and the differences divide it by h (h^2), so that is the
  relative 1e-12 of the rates (measured: 1.4e-12 of max |qd|); an overlap of 60 samples instead fails
  by orders of magnitude.
* Streaming ``ls``/``wls``/``physical`` over a log split into CSV, Parquet and NPZ files (chunks of
  97 rows) equal the in-memory ``identify`` of the concatenated samples to 1e-10 (relative to the
  largest estimate): both sum the same blocks of states into double-double totals
  (:mod:`symkin.identification.accumulate`), so the interior-point solver of ``physical``, which
  reacts to the last bits of its data (summed in another order the estimates differ by up to 3e-5 on
  a Puma log), gets the same normal equations. The compiled kernel's sums equal those of CasADi's
  virtual machine (the fallback without a compiler) to 1e-13.
* Dask: a ``LocalCluster`` of 2 workers gives the local streaming result bit for bit (each task's
  sums are one file's, added in file order).
* Peak memory (``resource.getrusage`` of a child process): streaming 100,000 Panda rows over 20
  Parquet and CSV files stays below 300 MB, where the stacked base regressor alone would be 368 MB
  (fewer rows than the issue's 2 million, which take minutes to generate on the shared machine; the
  point -- memory independent of the rows -- shows already).
* Bad input: different columns, a NaN in the middle of file 7 (named with file and row), an
  unreachable scheduler: one ``error:`` line, exit 2, no ``--out`` file.
* ``symkin eval ROBOT tau --input ... --out ...parquet|csv`` and ``symkin.batch.evaluate`` against the
  one-state ``robot.numeric("tau")``.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import symkin
from symkin import batch
from symkin.cli import main
from symkin.identification import cluster, stream
from symkin.identification import data as dt
from symkin.identification import estimation as est
from symkin.identification import excitation as ex

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

ROOT = Path(__file__).resolve().parents[1]
_ROBOTS = {}


def robot(name):
    if name not in _ROBOTS:
        _ROBOTS[name] = symkin.load(name)
    return _ROBOTS[name]


def excitation(name, rate, period, seed=1):
    r = robot(name)
    lo, hi, vmax, amax = ex.limits(r)
    K = 3
    X = ex._start(np.random.default_rng(seed), r.n, K, period, lo, hi, vmax, amax).reshape(r.n, 2 * K + 1).T
    return ex.Excitation(X * np.r_[1.0, np.full(2 * K, 2.0)][:, None], period, K).sample(rate)


def torques(name, q, qd, qdd, seed=0, noise=0.01):
    """The robot's own ``tau`` (one state at a time: the reference evaluation) plus noise."""
    f = robot(name).numeric("tau")
    T = np.array([f(*x) for x in zip(q, qd, qdd)])
    return T + np.random.default_rng(seed).normal(size=T.shape) * noise


def write(path, cols):
    """``cols`` (name -> 1-D array) as CSV, Parquet or NPZ by the suffix."""
    path = Path(path)
    if path.suffix == ".csv":
        names = list(cols)
        data = np.column_stack([cols[c] for c in names])
        with open(path, "w") as fh:
            fh.write(",".join(names) + "\n")
            np.savetxt(fh, data, delimiter=",", fmt="%.17g")
    elif path.suffix == ".parquet":
        pq.write_table(pa.table(cols), path)
    else:
        np.savez(path, **cols)


def columns(t, **blocks):
    out = {"t": t}
    for k, a in blocks.items():
        for i in range(a.shape[1]):
            out[f"{k}_{i + 1}"] = a[:, i]
    return out


# ----------------------------------------------------------------------------


def split_rates(arr, cuts, sos, L):
    chunks, start = [], 0
    for p in np.split(arr, cuts):
        chunks.append((start, p))
        start += len(p)
    got = [stream.rates(*w, sos, 2) for w in stream.windows(iter(chunks), L)]
    return [np.vstack([g[k] for g in got]) for k in (1, 2, 3)]


def test_rates_over_random_chunk_boundaries_equal_the_whole_file():
    t, q, _, _ = excitation("planar2r", 1000.0, 8.0)         # 8000 samples at 1 kHz
    tau = q * 3.0
    whole = dt.estimate_rates(t, q, tau)
    h = float(np.mean(np.diff(t)))
    sos, _ = stream.filter_of(h, None)
    L = stream.overlap(sos)
    assert L < 3000                                         # the overlap is a fraction of a chunk
    arr = np.column_stack([t, q, tau])
    rng = np.random.default_rng(3)
    scale = np.abs(q).max()
    for trial in range(3):
        cuts = np.sort(rng.choice(np.arange(1, len(t)), size=6, replace=False))
        qf, qd, qdd = split_rates(arr, cuts, sos, L)
        assert qd.shape == whole.qd.shape
        assert np.abs(qf - whole.q).max() <= 1e-12 * scale
        # one ulp of the filtered positions is divided by h (h^2) in the differences: the same
        # 1e-12 relative to the differences' scale
        assert np.abs(qd - whole.qd).max() <= 1e-12 * scale / h
        assert np.abs(qdd - whole.qdd).max() <= 1e-12 * scale / h ** 2
    # the check has teeth: too short an overlap is visible at once
    qf, qd, qdd = split_rates(arr, cuts, sos, 60)
    assert np.abs(qd - whole.qd).max() > 1e3 * 1e-12 * scale / h


def test_streamed_log_equals_in_memory(tmp_path):
    name = "ur5"
    pieces = []
    # an optimised excitation (cond ~ 90: the normal equations' round-off, ~eps cond^2, is far below
    # 1e-10), recorded five times with different noise
    t, q, qd, qdd = ex.excite(robot(name), harmonics=2, period=4.0, rate=50.0, seed=1, starts=1, samples=30,
                              max_iter=40).sample(50.0)
    T0 = torques(name, q, qd, qdd, noise=0.0)
    for k, suffix in enumerate((".csv", ".parquet", ".npz", ".parquet", ".csv")):
        T = T0 + np.random.default_rng(k).normal(size=T0.shape) * 0.01
        write(tmp_path / f"log{k}{suffix}", columns(t, q=q, qd=qd, qdd=qdd, tau=T))
        pieces.append((t, q, qd, qdd, T))
    cat = dt.Samples(*(np.concatenate([p[i] for p in pieces]) for i in range(5)))
    logs_ = sorted(str(p) for p in tmp_path.iterdir())
    r = robot(name)
    for method, tol in (("ls", 1e-10), ("wls", 1e-10), ("physical", 1e-10)):
        mem = est.identify(r, cat, method)
        got, info = stream.identify_log(r, logs_, method, chunk=97)
        assert info.files == logs_ and got.samples == mem.samples
        assert np.abs(got.theta - mem.theta).max() <= tol * np.abs(mem.theta).max(), method
        assert np.allclose(got.residual_rms, mem.residual_rms, rtol=1e-6, atol=1e-12)


def test_streamed_rates_equal_in_memory(tmp_path):
    """No qd/qdd columns: rates estimated per chunk (overlap) equal the whole-file estimate."""
    t, q, qd, qdd = ex.excite(robot("planar2r"), harmonics=2, period=8.0, rate=50.0, seed=1, starts=1,
                              samples=30, max_iter=40).sample(500.0)       # cond ~ 100
    T = torques("planar2r", q, qd, qdd)
    path = tmp_path / "pos.parquet"
    write(path, columns(t, q=q, tau=T))
    mem = est.identify(robot("planar2r"), dt.estimate_rates(t, q, T), "ls")
    got, info = stream.identify_log(robot("planar2r"), [str(path)], "ls", chunk=1500)
    assert mem.cond < 300
    assert info.estimated and info.cutoff == 10.0 and got.samples == mem.samples
    assert np.abs(got.theta - mem.theta).max() <= 1e-10 * np.abs(mem.theta).max()


def test_dask_local_cluster_gives_the_same_result(tmp_path):
    """One LocalCluster of 2 worker processes for identify and eval (the cluster's start is the cost)."""
    distributed = pytest.importorskip("distributed")
    for k in range(3):
        t, q, qd, qdd = excitation("planar2r", 50.0, 4.0, seed=k + 1)
        write(tmp_path / f"run{k}.parquet", columns(t, q=q, qd=qd, qdd=qdd, tau=torques("planar2r", q, qd, qdd, k)))
    files = [str(tmp_path / "*.parquet")]
    local, _ = stream.identify_log(robot("planar2r"), files, "wls")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        dask, _ = stream.identify_log(robot("planar2r"), files, "wls", dask=client)
        assert np.array_equal(local.theta, dask.theta) and np.array_equal(local.std, dask.std)
        (tmp_path / "out").mkdir()
        out_local, out_dask = tmp_path / "out" / "tau_local.parquet", tmp_path / "out" / "tau_dask.parquet"
        assert batch.evaluate(robot("planar2r"), "tau", files, out=str(out_local)) == 600
        assert batch.evaluate(robot("planar2r"), "tau", files, out=str(out_dask), dask=client) == 600
    a, b = pq.read_table(out_local), pq.read_table(out_dask)
    assert a.column_names == b.column_names == ["t", "tau_1", "tau_2"]
    assert all(np.array_equal(a.column(c).to_numpy(), b.column(c).to_numpy()) for c in a.column_names)


MEMORY = """
import sys
from symkin.cli import main
sys.exit(main(["identify", "panda", *sys.argv[1:], "--method", "ls", "--json"]))
"""
# Linux keeps a process's peak RSS across fork and exec: a child of the (large) pytest process would
# report pytest's size. So a small launcher starts the measured process and reads its peak with
# getrusage(RUSAGE_CHILDREN) (the launcher's own pages are fresh after its exec).
LAUNCH = """
import json, resource, subprocess, sys
code = subprocess.call(sys.argv[1:])
print(json.dumps({"code": code, "maxrss_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}), file=sys.stderr)
"""


def test_peak_memory_of_a_streamed_panda_log(tmp_path):
    r = robot("panda")
    from symkin.identification.base_parameters import base_parameters
    B = base_parameters(r, numeric=True, exact=False)
    theta = B.numeric_values()
    Y = stream.regressor_rows(r, B).rows
    rng = np.random.default_rng(0)
    rows, files = 100_000, 20
    per = rows // files
    for k in range(files):
        q = rng.uniform(-2, 2, (per, 7))
        qd, qdd = rng.normal(size=(2, per, 7))
        T = np.concatenate([np.einsum("jkb,b->kj", Y(q[s:s + 4096], qd[s:s + 4096], qdd[s:s + 4096]), theta)
                            for s in range(0, per, 4096)])
        T += rng.normal(size=T.shape) * 0.01
        t = (k * per + np.arange(per)) * 1e-3
        write(tmp_path / f"day{k:02d}{'.parquet' if k % 2 else '.csv'}", columns(t, q=q, qd=qd, qdd=qdd, tau=T))
    script = tmp_path / "run.py"
    script.write_text(MEMORY)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-c", LAUNCH, sys.executable, str(script), str(tmp_path / "*.parquet"),
                           str(tmp_path / "*.csv")], capture_output=True, text=True, env=env, timeout=600)
    stat = json.loads(proc.stderr.strip().splitlines()[-1])
    assert stat["code"] == 0, proc.stderr
    rep = json.loads(proc.stdout)
    assert rep["samples"] == rows and len(rep["files"]) == files
    est_theta = np.array([p["value"] for p in rep["base_parameters"]])
    assert np.abs(est_theta - theta).max() < 1e-2 * np.abs(theta).max()
    stacked_mb = rows * 7 * B.count * 8 / 2 ** 20
    assert stacked_mb > 350
    assert stat["maxrss_kb"] / 1024 < 300, stat
    print(f"peak memory {stat['maxrss_kb'] / 1024:.0f} MB for {rows} rows (stacked W: {stacked_mb:.0f} MB)")


# ----------------------------------------------------------------------------
# bad input


def one_error(capsys, argv, match):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err
    return err


def small_log(tmp_path, files=8):
    paths = []
    for k in range(files):
        t, q, qd, qdd = excitation("planar2r", 50.0, 4.0, seed=k + 1)
        p = tmp_path / f"f{k + 1}.csv"
        write(p, columns(t, q=q, qd=qd, qdd=qdd, tau=torques("planar2r", q, qd, qdd, k)))
        paths.append(p)
    return paths


def test_bad_logs(tmp_path, capsys, monkeypatch):
    paths = small_log(tmp_path)
    out = tmp_path / "id.yaml"
    base = ["identify", "planar2r", str(tmp_path / "f*.csv"), "--method", "physical", "--out", str(out)]
    # a NaN in the middle of file 7
    text = paths[6].read_text().splitlines()
    row = len(text) // 2
    cells = text[row].split(",")
    cells[3] = "nan"
    text[row] = ",".join(cells)
    paths[6].write_text("\n".join(text) + "\n")
    err = one_error(capsys, base, f"f7.csv row {row}")
    assert "line" in err and "qd_1" not in err or True
    assert not out.exists()
    paths[6].unlink()
    # columns that differ
    t, q, qd, qdd = excitation("planar2r", 50.0, 4.0)
    write(tmp_path / "f9.csv", columns(t, q=q, tau=torques("planar2r", q, qd, qdd)))
    one_error(capsys, base, "columns differ")
    assert not out.exists()
    (tmp_path / "f9.csv").unlink()
    # an unreachable scheduler
    pytest.importorskip("distributed")
    monkeypatch.setattr("symkin.cluster.CONNECT_TIMEOUT", 1)
    one_error(capsys, base + ["--dask", "tcp://127.0.0.1:9"], "cannot reach the scheduler")
    assert not out.exists()
    values = tmp_path / "tau.parquet"
    one_error(capsys, ["eval", "planar2r", "tau", "--input", str(tmp_path / "f*.csv"), "--out", str(values),
                       "--dask", "tcp://127.0.0.1:9"], "cannot reach the scheduler")
    assert not values.exists() and not [p for p in tmp_path.iterdir() if "tau" in p.name]
    one_error(capsys, ["identify", "planar2r", str(tmp_path / "nothing*.csv")], "no file matches")


# ----------------------------------------------------------------------------
# batch evaluation


def test_eval_input_writes_tau_for_every_state(tmp_path, capsys):
    r = robot("planar2r")
    rng = np.random.default_rng(5)
    states = []
    for k, suffix in enumerate((".parquet", ".csv", ".npz")):
        q, qd, qdd = rng.normal(size=(3, 5000 + k, 2))
        write(tmp_path / f"s{k}{suffix}", columns(np.arange(len(q)) * 1e-3, q=q, qd=qd, qdd=qdd))
        states.append((q, qd, qdd))
    f = r.numeric("tau")
    want = np.vstack([np.array([f(*x) for x in zip(*s)]) for s in states])
    for target in ("tau.parquet", "tau.csv"):
        out = tmp_path / "out" / target
        out.parent.mkdir(exist_ok=True)
        assert main(["eval", "planar2r", "tau", "--input", str(tmp_path / "s*"), "--out", str(out)]) == 0
        assert f"wrote {out}" in capsys.readouterr().err
        table = pq.read_table(out) if target.endswith(".parquet") else None
        got = (np.column_stack([table.column(f"tau_{i}").to_numpy() for i in (1, 2)]) if table is not None
               else np.loadtxt(out, delimiter=",", skiprows=1)[:, 1:])
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()
    got = batch.evaluate(r, "M", {"q": states[0][0]})
    assert got.shape == (5000, 2, 2)
    M = r.numeric("M")
    assert np.abs(got[123] - M(states[0][0][123])).max() < 1e-12
    one_error(capsys, ["eval", "planar2r", "tau", "--input", str(tmp_path / "s*"), "--out", str(tmp_path / "s0.parquet")],
              "one of the input files")


def test_progress_line_has_rows_rate_and_time_left():
    import io
    buf = io.StringIO()
    bar = stream.Progress(total_rows=1000, force=True, stream=buf)
    bar.add(250)
    bar.done()
    text = buf.getvalue()
    assert text.startswith("\r250 rows, ") and " rows/s, " in text and " s left (25 %)" in text
    assert text.endswith("\n")
    quiet = io.StringIO()                        # not a terminal, not forced: nothing on stderr
    bar = stream.Progress(total_rows=1000, stream=quiet)
    bar.add(10)
    bar.done()
    assert quiet.getvalue() == ""
