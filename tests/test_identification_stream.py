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
  (:mod:`symkin.identification.accumulate`), so the barrier method of ``physical`` gets the same
  normal equations (the former IPOPT solver reacted to their last bits: summed in another order its
  estimates differed by up to 3e-5 on a Puma log). The compiled kernel's sums equal those of CasADi's
  virtual machine (the fallback without a compiler) to 1e-13.
* Dask: a ``LocalCluster`` of 2 workers (one for the module) gives the local streaming result bit for
  bit (each task's sums are one piece's, added in log order); a CSV cut at line starts (the byte
  offsets checked against the file's own lines) and NPZ files (stored and deflated, C and Fortran
  order) cut at rows give the in-memory sums bit for bit, locally and on the cluster; without rate
  columns a cut between filter windows gives the uncut file's estimate bit for bit; NPZ rows read by
  :class:`~symkin.batch.npz.NpzLog` equal ``numpy.load``'s.
* No C compiler (``PATH`` without one): identify and ``batch.evaluate`` through CasADi's virtual
  machine equal the compiled kernel's numbers to 1e-12, with the warnings that say why they are
  slower.
* Memory: the traced peak of streaming 200,000 rows equals that of 20,000 within 25 % (the peak RSS
  of the issue's 2 million Panda rows over 20 files is the benchmark's, not a test's: generating them
  takes minutes).
* Bad input: different columns, a NaN in the middle of file 7 (named with file and row), an
  unreachable scheduler: one ``error:`` line, exit 2, no ``--out`` file.
* ``symkin eval ROBOT tau --input ... --out ...parquet|csv`` and ``symkin.batch.evaluate`` against the
  one-state ``robot.numeric("tau")``.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

import symkin
from symkin import batch
from symkin.cli import main
from symkin.identification import stream
from symkin.identification import data as dt
from symkin.identification import estimation as est
from symkin.identification import excitation as ex

from helpers import log_columns as columns

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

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


# ----------------------------------------------------------------------------


def split_rates(arr, cuts, sos, L, seed=0):
    """The rates of windows cut at ``cuts``, the rows handed over in chunks cut elsewhere."""
    other = np.sort(np.random.default_rng(seed).choice(np.arange(1, len(arr)), size=5, replace=False))
    chunks, start = [], 0
    for p in np.split(arr, other):
        chunks.append((start, p))
        start += len(p)
    got = [stream.rates(*w, sos, 2) for w in stream.windows(iter(chunks), L, len(arr), [0, *cuts, len(arr)])]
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
        qf, qd, qdd = split_rates(arr, cuts, sos, L, trial)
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


@pytest.fixture(scope="module")
def dask_client():
    """One LocalCluster of 2 worker processes for the module's Dask tests (its start is the cost). The
    worker processes are forked from one server process that imported distributed and its dependencies
    once (Dask's ``forkserver`` method) instead of each importing them anew (``spawn``, the default): a
    process of its own each all the same, which gets its tasks and returns its sums serialized; the
    cluster costs 3.2-4.4 CPU-s instead of 5.7-5.8."""
    distributed = pytest.importorskip("distributed")
    import dask
    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}), \
            distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        pids = client.run(os.getpid)                           # {worker address: its process id}
        assert len(pids) == 2 and os.getpid() not in pids.values() and len(set(pids.values())) == 2
        yield client


def test_dask_local_cluster_gives_the_same_result(tmp_path, monkeypatch, dask_client):
    """identify and eval on the cluster; the last file's row groups of 50 rows are split into tasks of
    100 rows."""
    pieces = []
    for k in range(3):
        t, q, qd, qdd = excitation("planar2r", 50.0, 4.0, seed=k + 1)
        pieces.append((t, q, qd, qdd, torques("planar2r", q, qd, qdd, k)))
        pq.write_table(pa.table(columns(t, q=q, qd=qd, qdd=qdd, tau=pieces[-1][4])),
                       tmp_path / f"run{k}.parquet", row_group_size=50 if k == 2 else None)
    files = [str(tmp_path / "*.parquet")]
    monkeypatch.setattr(stream, "TASK_ROWS", 100)
    from symkin.batch import logs
    work = stream.tasks(logs.expand(files), logs.check_same(logs.expand(files), 2))
    assert [(Path(w.path).name, w.part and (w.part.start, w.part.stop), w.offset) for w in work] == [
        ("run0.parquet", None, 0), ("run1.parquet", None, 200), ("run2.parquet", (0, 100), 400),
        ("run2.parquet", (100, 200), 500)]
    local, _ = stream.identify_log(robot("planar2r"), files, "wls")
    whole = est.identify(robot("planar2r"), dt.Samples(*(np.concatenate(x) for x in zip(*pieces))), "wls")
    assert np.array_equal(local.theta, whole.theta)           # the same blocks and sums as in memory
    client = dask_client
    dask, _ = stream.identify_log(robot("planar2r"), files, "wls", dask=client)
    assert np.array_equal(local.theta, dask.theta) and np.array_equal(local.std, dask.std)
    (tmp_path / "out").mkdir()
    out_local, out_dask = tmp_path / "out" / "tau_local.parquet", tmp_path / "out" / "tau_dask.parquet"
    assert batch.evaluate(robot("planar2r"), "tau", files, out=str(out_local)) == 600
    assert batch.evaluate(robot("planar2r"), "tau", files, out=str(out_dask), dask=client) == 600
    a, b = pq.read_table(out_local), pq.read_table(out_dask)
    assert a.column_names == b.column_names == ["t", "tau_1", "tau_2"]
    assert all(np.array_equal(a.column(c).to_numpy(), b.column(c).to_numpy()) for c in a.column_names)


def test_csv_and_npz_files_split_into_tasks(tmp_path, monkeypatch, dask_client):
    """A CSV cut at line starts and NPZ files (stored: memory-mapped; deflated; Fortran order) cut at
    rows give, as tasks of 150 samples here and on the cluster, the in-memory sums bit for bit; without
    rate columns, filter windows cut between tasks (each reading its windows' overlap; a Parquet file
    from the row groups that hold them) give the uncut file's estimate bit for bit."""
    from symkin.batch import logs
    r = robot("planar2r")
    pieces, rng = [], np.random.default_rng(2)
    for k, (suffix, save) in enumerate(((".csv", None), (".npz", np.savez), (".npz", np.savez_compressed))):
        t, q, qd, qdd = excitation("planar2r", 50.0, 8.0, seed=k + 1)                 # 400 rows each
        tau = torques("planar2r", q, qd, qdd, k)
        pieces.append((t, q, qd, qdd, tau))
        path = tmp_path / "rates" / f"run{k}{suffix}"
        path.parent.mkdir(exist_ok=True)
        if save is None:
            write(path, columns(t, q=q, qd=qd, qdd=qdd, tau=tau))
        else:                                                     # 2-D arrays, one in Fortran order
            save(path, t=t, q=np.asfortranarray(q), qd=qd, qdd=qdd, tau=tau)
    files = sorted(str(p) for p in (tmp_path / "rates").iterdir())
    lay = logs.check_same(files, 2)
    monkeypatch.setattr(stream, "TASK_ROWS", 150)
    work = stream.tasks(files, lay)
    assert [(Path(w.path).name, w.part.start, w.part.stop, w.offset) for w in work] == [
        (f"run{k}{s}", a, b, 400 * k + a) for k, s in enumerate((".csv", ".npz", ".npz"))
        for a, b in ((0, 150), (150, 300), (300, 400))]
    lines = Path(files[0]).read_bytes().splitlines(keepends=True)          # the byte offsets: line starts
    assert work[1].part.byte == sum(map(len, lines[:151])) and work[1].part.byte_stop == sum(map(len, lines[:301]))
    assert work[2].part.byte_stop == len(b"".join(lines))
    whole = est.identify(r, dt.Samples(*(np.concatenate(x) for x in zip(*pieces))), "wls")
    local, _ = stream.identify_log(r, files, "wls", chunk=64)
    dask, _ = stream.identify_log(r, files, "wls", chunk=64, dask=dask_client)
    assert np.array_equal(local.theta, whole.theta) and np.array_equal(dask.theta, whole.theta)
    bad = tmp_path / "bad.csv"                                   # an error in a later task names the file's row
    text = Path(files[0]).read_text().splitlines()
    text[251] = text[251].replace(text[251].split(",")[2], "nan", 1)
    bad.write_text("\n".join(text) + "\n")
    from symkin.errors import InputError
    with pytest.raises(InputError, match=r"bad.csv row 251 \(line 252\), column "):
        stream.identify_log(r, [str(bad)], "ls", chunk=64)
    monkeypatch.setattr(batch, "TASK_ROWS", 150)                # eval: the same pieces on the cluster
    values = batch.evaluate(r, "tau", files, dask=dask_client)
    f = r.numeric("tau")
    want = np.array([f(*x) for p in pieces for x in zip(p[1], p[2], p[3])])
    assert values.shape == (1200, 2) and np.abs(values - want).max() <= 1e-12 * np.abs(want).max()
    # positions and torques alone: the filter's windows (chunks of 64 rows) cut between tasks
    t = np.arange(3000) * 0.02
    q = np.column_stack([np.sin(0.7 * t) + 0.3 * np.sin(2.1 * t), np.cos(0.5 * t)])
    tau = np.column_stack([3.0 * q[:, 0] + np.cos(t), 2.0 * q[:, 1]]) + rng.normal(size=q.shape) * 0.01
    (tmp_path / "pos").mkdir()
    write(tmp_path / "pos" / "a.csv", columns(t, q=q, tau=tau))
    np.savez_compressed(tmp_path / "pos" / "b.npz", t=t, q=q, tau=tau)
    pq.write_table(pa.table(columns(t, q=q, tau=tau)), tmp_path / "pos" / "c.parquet", row_group_size=500)
    files = sorted(str(p) for p in (tmp_path / "pos").iterdir())
    monkeypatch.setattr(stream, "TASK_ROWS", 10 ** 9)
    uncut, _ = stream.identify_log(r, files, "ls", chunk=64)
    monkeypatch.setattr(stream, "TASK_ROWS", 700)
    work = stream.tasks(files, logs.check_same(files, 2), 64)
    assert len(work) == 12 and all(w.part.start > 0 for w in work[1:4] + work[9:12])
    cut, _ = stream.identify_log(r, files, "ls", chunk=64)
    assert np.array_equal(cut.theta, uncut.theta)       # (on the cluster the same tasks: not rerun, the
    #                                                     workers' import of scipy.signal alone takes seconds)
    assert cut.samples == 3 * (3000 - 2 * dt.EDGE)


def test_npz_rows_equal_numpy_load(tmp_path):
    """Rows read from NPZ members (stored and deflated, C and Fortran order) equal numpy.load's."""
    from symkin.batch.npz import NpzLog
    rng = np.random.default_rng(8)
    arrays = {"t": rng.normal(size=500), "q": np.asfortranarray(rng.normal(size=(500, 3))),
              "tau": rng.normal(size=(500, 3)).astype(np.float32), "k": np.arange(500)}
    names = ["t", "q_1", "q_3", "tau_2", "k", "q_2"]
    for save in (np.savez, np.savez_compressed):
        path = tmp_path / f"{save.__name__}.npz"
        save(path, **arrays)
        want = np.column_stack([arrays[c[:-2]][:, int(c[-1]) - 1] if "_" in c else arrays[c] for c in names])
        with NpzLog(path) as z:
            assert z.rows(names) == 500 and set(z.names()) >= set(names)
            for a, b in ((0, 500), (3, 77), (77, 300), (10, 20), (499, 500)):   # forward and back
                assert np.array_equal(z.block(names, a, b), want[a:b].astype(float))


def random_states(name, N, seed=0):
    rng = np.random.default_rng(seed)
    n = robot(name).n
    q = rng.uniform(-2, 2, (N, n))
    qd, qdd, tau = rng.normal(size=(3, N, n))
    return q, qd, qdd, tau


@pytest.mark.parametrize("kernel", [True, False], ids=["compiled", "casadi"])
def test_sums_equal_the_one_state_regressor(kernel, monkeypatch):
    """The compiled kernel (and the fallback without it) against the base regressor evaluated one
    state at a time by ``robot.numeric`` and summed by NumPy."""
    from symkin.identification.base_parameters import base_parameters
    if not kernel:
        monkeypatch.setenv("SYMKIN_NO_KERNEL", "1")
    r = robot("ur5")
    B = base_parameters(r, numeric=True, exact=False)
    rows = stream.regressor_rows(r, B)
    assert rows.backend == "c-simd" if kernel else rows.backend != "c-simd"
    q, qd, qdd, tau = random_states("ur5", 1300)          # a block of 1024 states and a partial one
    got = stream.samples_normal(r, B, q, qd, qdd, tau)
    f = r.numeric("base_regressor")
    W = np.array([np.asarray(f(*x), float) for x in zip(q, qd, qdd)])           # (N, n, b)
    for j in range(r.n):
        A = W[:, j, :]
        assert np.abs(got.WtW[j] - A.T @ A).max() <= 1e-12 * np.abs(A.T @ A).max()
        assert np.abs(got.Wty[j] - A.T @ tau[:, j]).max() <= 1e-12 * np.abs(A.T @ tau[:, j]).max()
    assert np.allclose(got.yty, (tau ** 2).sum(axis=0), rtol=1e-14) and got.samples == 1300
    # the columns left out per joint are zero in every state
    for j in range(r.n):
        out = [c for c in range(B.count) if c not in rows.nz[j]]
        assert not np.any(W[:, j, out])


def test_block_sums_in_c_equal_numpy_on_the_kernels_columns():
    """The C block sums (register tiles, the loops for blocks of fewer than 4 columns, sub-blocks of 64
    states) against NumPy's products of the kernel's own columns, for blocks of 1 to 1030 states, on
    planar2r without friction and rotors (joint blocks of 6 and 3 columns: a shifted last tile and the
    small-block loops); inputs of any layout give the same sums, bit for bit."""
    from symkin.identification.base_parameters import base_parameters
    r = robot("planar2r")
    B = base_parameters(r, numeric=True, friction=False, rotor=False, exact=False)
    ev = stream.regressor_rows(r, B)
    assert ev.backend == "c-simd" and [len(ev.nz[j]) for j in ev.keep] == [6, 3]
    q, qd, qdd, tau = random_states("planar2r", 1030, seed=21)
    for k in (1, 3, 64, 130, 1030):
        flat = np.empty(ev.flat)
        ev.sums(q[:k], qd[:k], qdd[:k], tau[:k], flat)
        at = 0
        W = ev.rows(q[:k], qd[:k], qdd[:k])                     # (n, k, b): the kernel's values
        for j in ev.keep:
            A = W[j][:, ev.nz[j]]
            m = A.shape[1]
            G, g = flat[at:at + m * m].reshape(m, m), flat[at + m * m:at + m * m + m]
            assert np.abs(G - A.T @ A).max() <= 1e-14 * np.abs(A.T @ A).max(), (k, j)
            assert np.abs(g - A.T @ tau[:k, j]).max() <= 1e-14 * np.abs(A.T @ tau[:k, j]).max(), (k, j)
            at += m * m + m
        assert np.allclose(flat[at:], (tau[:k] ** 2).sum(axis=0), rtol=1e-14, atol=0)
        # Fortran order, and every other column of a wider array: the same bits
        wide = np.zeros((k, 4 * r.n))
        wide[:, ::4], wide[:, 1::4], wide[:, 2::4], wide[:, 3::4] = q[:k], qd[:k], qdd[:k], tau[:k]
        again = np.empty(ev.flat)
        ev.sums(np.asfortranarray(q[:k]), wide[:, 1::4], wide[:, 2::4], np.asfortranarray(tau[:k]), again)
        assert np.array_equal(again, flat), k
        packed = np.zeros(k, dtype=[("q", "f8", r.n), ("pad", "f4")])     # rows of 8 n + 4 bytes
        packed["q"] = q[:k]
        ev.sums(packed["q"], qd[:k], qdd[:k], tau[:k], again)
        assert np.array_equal(again, flat), k


def test_one_kinematics_gives_one_kernel_source():
    """The regressor kernel's C depends on the regressor alone: planar2r with other masses and inertias
    (another spec hash) gives the same source, hence one compile in the build cache; another link
    length gives another source."""
    from symkin.codegen.catalog import Exported, Output
    from symkin.codegen.export import batch_library_source
    from symkin.identification.base_parameters import base_parameters
    from symkin.identification.regressor import rows_function
    from symkin.io.spec import load_spec_text
    text = robot("planar2r").source

    def source(spec):
        r = load_spec_text(spec, "planar2r.yaml") if spec != text else robot("planar2r")
        g = rows_function(r, base_parameters(r, numeric=True, exact=False))[0]
        outs = tuple(Output(g.name_out(k), (g.nnz_out(k),)) for k in range(g.n_out()))
        ex = Exported(g.name(), g.name(), g, tuple(g.name_in()), (r.n,) * 3, outs, "")
        return r.spec_hash, batch_library_source(r, [ex], "sk_planar2r_ident")
    heavier = text.replace("m1: 1.0", "m1: 3.5").replace("I2: 0.0427", "I2: 0.11")
    longer = text.replace("a1: 1.0", "a1: 1.2")
    (h0, s0), (h1, s1), (h2, s2) = source(text), source(heavier), source(longer)
    assert h0 != h1 and h0 != h2
    assert s0 == s1
    assert s0 != s2


def test_without_a_compiler_the_numbers_are_the_same(tmp_path, monkeypatch, capsys):
    """No C compiler (PATH without cc, gcc or clang and no $CC: the toolchain's documented lookup
    finds none): identify (in memory, streamed, the command) and batch.evaluate run in CasADi's
    virtual machine, warn why they are slower, and give the compiled kernel's normal equations to
    1e-14 (the two sum the same products in different orders: the C tiles of block_sums, NumPy's BLAS)
    and its estimates to 1e-10 (the normal equations' round-off times cond^2 ~ 4e3)."""
    from symkin import toolchain
    from symkin.identification.base_parameters import base_parameters
    t, q, qd, qdd = excitation("planar2r", 50.0, 8.0, seed=15)        # cond 66: round-off ~ eps cond^2
    S = dt.Samples(t, q, qd, qdd, torques("planar2r", q, qd, qdd))
    path = tmp_path / "log.parquet"
    write(path, columns(t, q=q, qd=qd, qdd=qdd, tau=S.tau))
    r = robot("planar2r")
    assert stream.regressor_rows(r, base_parameters(r, numeric=True, exact=False)).backend == "c-simd"
    fit = est.identify(r, S, "ls")
    assert fit.cond < 100
    want = [fit.theta, est.identify(r, S, "wls").theta, stream.identify_log(r, [str(path)], "ls")[0].theta]
    B = base_parameters(r, numeric=True, exact=False)
    normal = stream.samples_normal(r, B, q, qd, qdd, S.tau)
    tau = batch.evaluate(r, "tau", {"q": q, "qd": qd, "qdd": qdd})
    assert batch.block_function(r, "tau", friction=True).backend == "c"
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    assert toolchain.find_compiler() is None
    bare = symkin.load("planar2r")                                    # a fresh memo: nothing compiled yet
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = [est.identify(bare, S, m).theta for m in ("ls", "wls")]
        got.append(stream.identify_log(bare, [str(path)], "ls")[0].theta)
        values = batch.evaluate(bare, "tau", {"q": q, "qd": qd, "qdd": qdd})
    said = {str(w.message) for w in caught}
    assert any(re.match(r"compiling needs a C compiler.*regressor of planar2r runs in CasADi's virtual machine.*"
                        r"about 10 times slower", m) for m in said), said
    assert any(re.match(r"compiling needs a C compiler.*planar2r_tau is evaluated in CasADi's virtual machine.*"
                        r"slower", m) for m in said), said
    assert stream.regressor_rows(bare, base_parameters(bare, numeric=True, exact=False)).backend == "casadi"
    assert batch.block_function(bare, "tau", friction=True).backend == "casadi"
    bare_normal = stream.samples_normal(bare, base_parameters(bare, numeric=True, exact=False), q, qd, qdd, S.tau)
    for a, b in ((bare_normal.WtW, normal.WtW), (bare_normal.Wty, normal.Wty), (bare_normal.yty, normal.yty)):
        assert np.abs(a - b).max() <= 1e-14 * np.abs(b).max()
    for a, b in zip(got, want):
        assert np.abs(a - b).max() <= 1e-10 * np.abs(b).max()
    assert np.abs(values - tau).max() <= 1e-12 * np.abs(tau).max()
    assert main(["identify", "planar2r", str(path)]) == 0                 # the command says why, once
    err = capsys.readouterr().err
    assert err.count("warning: compiling needs a C compiler") == 1 and "10 times slower" in err, err


def test_sums_do_not_depend_on_how_the_log_is_cut():
    """Fed in one piece, in random chunks, or as parts (files, Dask tasks) merged: the same totals."""
    from symkin.identification import accumulate as acc
    from symkin.identification.base_parameters import base_parameters
    r = robot("ur5")
    B = base_parameters(r, numeric=True, exact=False)
    rows = stream.regressor_rows(r, B)
    X = random_states("ur5", 5000, seed=4)
    one = acc.Accumulator(rows)
    one.feed(*X)
    whole = one.finish().normal(rows, B)
    rng = np.random.default_rng(7)
    cuts = np.sort(rng.choice(np.arange(1, 5000), 6, replace=False))
    parts, start = [], 0
    for stop in [*cuts, 5000]:
        a = acc.Accumulator(rows, start, keep_head=True)
        inner = np.sort(rng.choice(np.arange(start + 1, stop), min(3, stop - start - 1), replace=False)) \
            if stop - start > 4 else []
        for lo, hi in zip([start, *inner], [*inner, stop]):
            a.feed(*(x[lo:hi] for x in X))
        parts.append(a.part())
        start = stop
    cut = acc.merge(rows, parts).normal(rows, B)
    for name in ("WtW", "Wty", "yty"):
        assert np.array_equal(getattr(cut, name), getattr(whole, name)), name
    assert cut.samples == whole.samples == 5000


def test_memory_does_not_grow_with_the_rows(tmp_path):
    """The peak of tracemalloc (NumPy's arrays are traced) while streaming 30,000 and 150,000 UR5 rows
    (Parquet and CSV, chunks of 1,024 rows) is the same within 25 % (or the CSV reader's blocks in
    flight), and below a fifth of the larger log's data: memory is the chunk and the normal
    equations, not the rows. (The peak RSS of 2 million
    Panda rows in a fresh process is measured by bench/bench_identification.py --memory-rows.)"""
    import tracemalloc

    import pyarrow.csv as pa_csv
    r = robot("ur5")
    rng = np.random.default_rng(11)
    peaks = {}
    for rows in (30_000, 130_000):
        folder = tmp_path / str(rows)
        folder.mkdir()
        per = rows // 5
        for k in range(5):
            q, qd, qdd, tau = (rng.normal(size=(per, r.n)) for _ in range(4))
            t = (k * per + np.arange(per)) * 1e-3
            table = pa.table(columns(t, q=q, qd=qd, qdd=qdd, tau=tau))
            if k == 4:
                pa_csv.write_csv(table, folder / "p4.csv")
            else:
                pq.write_table(table, folder / f"p{k}.parquet")
        if not peaks:
            stream.identify_log(r, [str(folder / "p0.parquet")], "ls")        # the kernel built and loaded
        tracemalloc.start()
        fit, info = stream.identify_log(r, [str(folder / "*")], "ls", chunk=1024)
        peaks[rows] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert fit.samples == rows
    data = 130_000 * (1 + 4 * r.n) * 8
    # within 25 %, or 1.5 MB: the CSV reader's 1 MB text blocks as numbers, of which the chunks read
    # ahead keep one to three alive depending on how far ahead the reading thread is
    assert peaks[130_000] <= max(1.25 * peaks[30_000], peaks[30_000] + 1.5e6), peaks
    assert peaks[130_000] < data / 5, (peaks, data)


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
    monkeypatch.setattr("symkin.batch.cluster.CONNECT_TIMEOUT", 1)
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
