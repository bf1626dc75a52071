"""The casadi target: ``NAME_<key>.casadi``, each written by ``casadi.Function.save``.

These keep CasADi's own conventions (column-major matrices, the registry's input names);
``casadi.Function.load`` reads them and their derivatives (``jacobian()``) work, since an
SX function is saved with its expression graph. The format is ASCII and deterministic.
"""
from __future__ import annotations

import os
import tempfile


def saved_text(function) -> str:
    """What ``function.save(path)`` writes (ASCII text), without leaving a file behind."""
    fd, path = tempfile.mkstemp(suffix=".casadi")
    os.close(fd)
    try:
        function.save(path)
        with open(path, "r", encoding="ascii", newline="") as fh:
            return fh.read()
    finally:
        os.unlink(path)


def render_casadi(exported, name) -> dict:
    """``{filename: text}`` of the casadi target: ``NAME_<key>.casadi`` holds the function ``NAME_<key>``
    (renamed when the export's name is not the robot's: ``--name arm`` gives ``arm_M``, not ``planar2r_M``)."""
    return {f"{name}_{e.key}.casadi": saved_text(_named(e.function, f"{name}_{e.key}")) for e in exported}


def _named(f, name):
    """``f`` under the name ``name`` (the same expression graph, inputs and outputs)."""
    if f.name() == name:
        return f
    x = f.sx_in()
    return type(f)(name, x, f.call(x), f.name_in(), f.name_out())
