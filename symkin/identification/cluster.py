"""Identification on a Dask cluster (``--dask ADDRESS`` or ``--dask local:N``; ``pip install 'symkin[dask]'``).

One task per file, or per run of row groups of a large Parquet file with rate columns
(:func:`~symkin.identification.stream.tasks`): the worker unpickles the robot (its model, not its compiled functions), builds the
regressor kernel once per worker process, streams its file chunk by chunk exactly as
:func:`~symkin.identification.stream.file_part` does on one machine (the file's first sample is the
log's sample ``offset``, counted by the client), and returns the file's
:class:`~symkin.identification.accumulate.Part` (its totals, ``n b^2`` doubles, and the states of at most
two unfinished blocks); the client merges them in file order, the same reduction as the local path,
so the estimate is the same to the last bit.
The files must be readable by the workers under the same paths (a shared file system; tested:
a local directory with a ``LocalCluster``).
"""
from __future__ import annotations

from ..batch.cluster import connected
from ..errors import InputError

_WORKER = {}


def _task(spec, B_names, friction, rotor, task, lay, cutoff, chunk):
    """On a worker: the :class:`~symkin.identification.accumulate.Part` of one file (or row groups)."""
    from .base_parameters import base_parameters
    from .stream import file_part
    key = (spec, friction, rotor)
    if key not in _WORKER:
        import pickle
        robot = pickle.loads(spec)
        B = base_parameters(robot, numeric=True, friction=friction, rotor=rotor, exact=False)
        _WORKER[key] = (robot, B)
    robot, B = _WORKER[key]
    if list(B.names) != list(B_names):
        raise RuntimeError("the worker's base parameters differ from the client's")
    return file_part(robot, B, task, lay, cutoff, chunk)


def map_files(robot, B, work, lay, cutoff, chunk, address, friction=True, rotor=True):
    """The :class:`~symkin.identification.accumulate.Part` of each :class:`~symkin.identification.stream.Task`
    of ``work`` (:func:`~symkin.identification.stream.tasks`), in log order, from Dask tasks."""
    import copy
    import pickle
    try:
        spec = pickle.dumps(copy.copy(robot))          # a fresh memo: the model, no compiled functions
    except Exception as exc:                      # noqa: BLE001
        raise InputError(f"--dask: {robot.name} cannot be sent to the workers ({exc})") from None
    with connected(address) as c:
        futures = [c.submit(_task, spec, list(B.names), friction, rotor, task, lay, cutoff, chunk, pure=False)
                   for task in work]
        return c.gather(futures)
