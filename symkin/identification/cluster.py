"""Identification on a Dask cluster (``--dask ADDRESS`` or ``--dask local:N``; ``pip install 'symkin[dask]'``).

One task per file: the worker unpickles the robot (its model, not its compiled functions), builds the base regressor function once per worker process, streams its file chunk by
chunk exactly as :func:`~symkin.identification.stream.file_normal` does on one machine, and
returns the file's :class:`~symkin.identification.stream.Normal` (``n b^2`` doubles); the client adds
them in file order, the same reduction as the local path, so the estimate is the same to the last bit.
The files must be readable by the workers under the same paths (a shared file system; tested:
a local directory with a ``LocalCluster``).
"""
from __future__ import annotations

from ..batch.cluster import connected
from ..errors import InputError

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
    with connected(address) as c:
        futures = [c.submit(_task, spec, list(B.names), friction, rotor, f, lay, cutoff, chunk, pure=False)
                   for f in files]
        return c.gather(futures)
