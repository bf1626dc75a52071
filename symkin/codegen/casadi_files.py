"""The casadi target: ``NAME_<key>.casadi``, each a serialized CasADi Function.

These keep CasADi's own conventions (column-major matrices, the registry's input names);
``casadi.Function.load`` reads them and their derivatives (``jacobian()``) work, since an
SX function is serialized with its expression graph.
"""
from __future__ import annotations


def render_casadi(exported, name) -> dict:
    """``{filename: text}``: ``Function.serialize()`` is deterministic, so the bytes are reproducible."""
    return {f"{name}_{e.key}.casadi": e.function.serialize() for e in exported}
