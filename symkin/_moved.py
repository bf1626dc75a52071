"""The flat module paths of symkin 0.1 (``symkin.spec``, ``symkin.urdf``, ...), kept importable.

The modules moved into packages (``symkin.io.spec``, ...); importing an old path gives the module
at its new place (the same object), so user scripts written against the first release keep working.
"""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

MOVED = {
    "symkin.expr": "symkin.io.expr",
    "symkin.spec": "symkin.io.spec",
    "symkin.urdf": "symkin.io.urdf",
    "symkin.loader": "symkin.io.load",
    "symkin.lagrange": "symkin.dynamics.lagrange",
    "symkin.rnea": "symkin.dynamics.recursive",
    "symkin.ik_analytic": "symkin.inverse_kinematics.analytic",
    "symkin.ik_fast": "symkin.inverse_kinematics.compiled",
    "symkin.ik_nlp": "symkin.inverse_kinematics.nlp",
    "symkin.methods": "symkin.robot",
    "symkin.fileio": "symkin.output",
}


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, name, path=None, target=None):
        return importlib.util.spec_from_loader(name, self) if name in MOVED else None

    def create_module(self, spec):
        return importlib.import_module(MOVED[spec.name])

    def exec_module(self, module):
        pass


def install():
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder())
