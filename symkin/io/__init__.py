"""Robot descriptions in, :class:`symkin.robot.Robot` out: :mod:`~symkin.io.spec` (the YAML spec:
DH, modified DH, PoE), :mod:`~symkin.io.urdf`, and :mod:`~symkin.io.load` (``symkin.load``: a built-in
name, a spec or a URDF). :mod:`~symkin.io.expr` parses spec values without ``eval``.
:mod:`~symkin.io.yamlsafe` is the bounded, strict YAML loader; :mod:`~symkin.io.identified` writes an
identified robot back as a spec or URDF (``identify --out``).
"""
from __future__ import annotations

from .load import builtin_names, builtin_text, load

__all__ = ["load", "builtin_names", "builtin_text"]
