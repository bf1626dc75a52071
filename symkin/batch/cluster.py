"""Dask for symkin's work over many files (``--dask ADDRESS`` or ``--dask local:N``; ``pip install 'symkin[dask]'``).

:func:`client` connects (or starts a local cluster); :func:`map_tasks` runs ``fn(robot, *args)`` as one
task per item, the robot sent once and unpickled once per worker process. Batch evaluation
(:mod:`symkin.batch`) and identification (:mod:`symkin.identification.cluster`) use it.
"""
from __future__ import annotations

import contextlib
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


#: on a worker: the robots unpickled so far, by their pickled bytes
_ROBOTS = {}


def _run(spec, fn, args):
    """On a worker: ``fn(robot, *args)`` with the robot unpickled once per worker process."""
    if spec not in _ROBOTS:
        import pickle
        _ROBOTS[spec] = pickle.loads(spec)
    return fn(_ROBOTS[spec], *args)


@contextlib.contextmanager
def connected(address):
    """The client of :func:`client` for the duration of a ``with``, then closed (unless the caller gave
    its own client); the scheduler's shutdown chatter is kept off the user's terminal."""
    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)
    try:
        c, cluster = client(address)
    except BaseException:
        quiet.setLevel(level)
        raise
    try:
        yield c
    finally:
        if not hasattr(address, "submit"):
            c.close()
        if cluster is not None:
            cluster.close()
        quiet.setLevel(level)


def map_tasks(robot, fn, arglist, address):
    """``fn(robot, *args)`` for each ``args`` of ``arglist`` as Dask tasks; yields the results in order
    (one held at a time on the client)."""
    import copy
    import pickle
    spec = pickle.dumps(copy.copy(robot))
    with connected(address) as c:
        futures = [c.submit(_run, spec, fn, args, pure=False) for args in arglist]
        for f in futures:
            yield f.result()
            f.release()
