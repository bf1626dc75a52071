"""The physically consistent solve (IPOPT) shared by the tests that identify the same data.

``identify --method ls --out`` and ``--method physical`` on one log solve the same NLP first (the fit
to the ``wls`` estimates, :func:`symkin.identification.estimation.physical`); a test file that checks
both methods on the same simulated logs would run each of these IPOPT solves twice. :func:`shared`
wraps ``estimation.physical`` so that a solve whose every input is bit-for-bit that of an earlier one
in this test run (any pytest-xdist worker) returns that solve's answer. The key is every input the
solve reads: the robot's name, layout, standard parameters and their typical sizes, ``K``, ``Rs``,
``theta``, the start, ``exact``, ``friction``, ``rotor`` and the IPOPT options; the answer is the very
array IPOPT returned, so the tests see the numbers they would see without the sharing.
"""
from __future__ import annotations

import hashlib
import os
import pickle
from contextlib import contextmanager

import numpy as np

from symkin.identification import estimation as est
from symkin.identification import parameters as par
from symkin.identification.feasible import typical


def _key(robot, B, Rs, theta, friction=True, rotor=True, start=None, exact=False) -> str:
    h = hashlib.sha256()

    def add(x):
        if x is None:
            h.update(b"<none>")
        elif isinstance(x, np.ndarray):
            a = np.ascontiguousarray(x, dtype=float)
            h.update(repr(a.shape).encode() + a.tobytes())
        else:
            h.update(repr(x).encode())
        h.update(b"|")

    add(robot.name)
    add(tuple(par.layout(robot).names))
    add(par.numeric_values(robot))
    add(typical(robot))
    add(tuple(B.names))
    add(np.asarray(B.K_numeric, float))
    add(None if Rs is None else np.asarray(Rs, float))
    add(np.asarray(theta, float))
    add(None if start is None else np.asarray(start, float))
    add((bool(friction), bool(rotor), bool(exact)))
    return h.hexdigest()


@contextmanager
def shared(folder):
    """Within the block, ``estimation.physical`` answers a repeated solve from ``folder`` (one pickle
    per solve, written atomically: two workers that solve the same NLP at once both write the same)."""
    original = est.physical

    def physical(robot, B, Rs, theta, friction=True, rotor=True, start=None, exact=False):
        path = folder / f"{_key(robot, B, Rs, theta, friction, rotor, start, exact)}.pkl"
        if path.exists():
            with open(path, "rb") as f:
                return pickle.load(f)
        out = original(robot, B, Rs, theta, friction, rotor, start=start, exact=exact)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with open(tmp, "wb") as f:
            pickle.dump(out, f)
        os.replace(tmp, path)
        return out

    physical.__wrapped__ = original
    est.physical = physical
    try:
        yield
    finally:
        est.physical = original
