"""Identification on a Dask cluster (``--dask ADDRESS`` or ``--dask local:N``; ``pip install 'symkin[dask]'``).

One task per file: the worker unpickles the robot (its model, not its compiled functions), builds the base regressor function once per worker process, streams its file chunk by
chunk exactly as :func:`~symkin.identification.stream.file_normal` does on one machine, and
returns the file's :class:`~symkin.identification.stream.Normal` (``n b^2`` doubles); the client adds
them in file order, the same reduction as the local path, so the estimate is the same to the last bit.
The files must be readable by the workers under the same paths (a shared file system; tested:
a local directory with a ``LocalCluster``).
"""
from __future__ import annotations

import logging

from ..errors import InputError

#: seconds to wait for a scheduler before giving up
CONNECT_TIMEOUT = 10


def client(address):
    """A ``distributed.Client`` for ``address`` (``local:N`` starts a local cluster of N worker
    processes, one thread each); an unreachable scheduler is an :class:`InputError`."""
    try:
        import distributed
    except ImportError:
        raise InputError("--dask needs dask.distributed (pip install 'symkin[dask]')") from None
    if hasattr(address, "submit"):
        return address, None
    address = str(address)
    if address.startswith("local:"):
        try:
            k = int(address.split(":", 1)[1])
        except ValueError:
            k = 0
        if k < 1:
            raise InputError(f"--dask {address}: local:N needs a positive number of workers N")
        cluster = distributed.LocalCluster(n_workers=k, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=logging.CRITICAL)
        return distributed.Client(cluster), cluster
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT), None
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--dask {address}: cannot reach the scheduler ({str(exc).splitlines()[0][:200]})") from None


_WORKER = {}


def _task(spec, B_names, friction, rotor, path, lay, cutoff, chunk):
    """On a worker: the :class:`Normal` of one file."""
    from .base_parameters import base_parameters
    from .stream import file_normal
    key = (spec, friction, rotor)
    if key not in _WORKER:
        import pickle
        robot = pickle.loads(spec)
        B = base_parameters(robot, numeric=True, friction=friction, rotor=rotor, exact=False)
        _WORKER[key] = (robot, B)
    robot, B = _WORKER[key]
    if list(B.names) != list(B_names):
        raise RuntimeError("the worker's base parameters differ from the client's")
    return file_normal(robot, B, path, lay, cutoff, chunk)


def map_files(robot, B, files, lay, cutoff, chunk, address, friction=True, rotor=True):
    """The :class:`Normal` of each file, in file order, from Dask tasks."""
    import copy
    import pickle
    try:
        spec = pickle.dumps(copy.copy(robot))          # a fresh memo: the model, no compiled functions
    except Exception as exc:                      # noqa: BLE001
        raise InputError(f"--dask: {robot.name} cannot be sent to the workers ({exc})") from None
    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)               # its shutdown chatter is not the user's business
    try:
        c, cluster = client(address)
    except BaseException:
        quiet.setLevel(level)
        raise
    try:
        futures = [c.submit(_task, spec, list(B.names), friction, rotor, f, lay, cutoff, chunk, pure=False)
                   for f in files]
        return c.gather(futures)
    finally:
        if not hasattr(address, "submit"):
            c.close()
        if cluster is not None:
            cluster.close()
        quiet.setLevel(level)


def _run(spec, fn, args):
    """On a worker: ``fn(robot, *args)`` with the robot unpickled once per worker process."""
    if spec not in _WORKER:
        import pickle
        _WORKER[spec] = pickle.loads(spec)
    return fn(_WORKER[spec], *args)


def map_tasks(robot, fn, arglist, address):
    """``fn(robot, *args)`` for each ``args`` of ``arglist`` as Dask tasks; yields the results in order
    (one held at a time on the client)."""
    import copy
    import pickle
    spec = pickle.dumps(copy.copy(robot))
    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)
    try:
        c, cluster = client(address)
    except BaseException:
        quiet.setLevel(level)
        raise
    try:
        futures = [c.submit(_run, spec, fn, args, pure=False) for args in arglist]
        for f in futures:
            yield f.result()
            f.release()
    finally:
        if not hasattr(address, "submit"):
            c.close()
        if cluster is not None:
            cluster.close()
        quiet.setLevel(level)
