"""The three expression engines behind one small interface.

Every algorithm in symkin (rigid-body maths, FK, Jacobians, Lagrange, RNEA, ...) is
written once against :class:`Engine` and runs with

* :data:`SYMPY`  -- exact SymPy matrices (printing, symbolic parameters, small arms),
* :data:`CASADI` -- CasADi SX (a shared expression DAG: fast build, codegen),
* :data:`NUMPY`  -- plain floats (numeric utilities, tests).

Matrices are always 2-D (a vector is n x 1), so slicing behaves the same in all three.
"""
from __future__ import annotations

import casadi as ca
import sympy as sp

from .base import Engine
from .casadi import CasadiEngine, sympy_to_casadi
from .numpy import NumpyEngine
from .sympy import SympyEngine

SYMPY = SympyEngine()
NUMPY = NumpyEngine()
CASADI = CasadiEngine()


def engine_of(*xs) -> Engine:
    """The engine an argument belongs to: CasADi beats SymPy beats NumPy."""
    found = NUMPY
    for x in xs:
        if ca is not None and isinstance(x, (ca.SX, ca.MX, ca.DM)):
            return CASADI
        if isinstance(x, (sp.Basic, sp.MatrixBase)):
            found = SYMPY
        elif isinstance(x, (list, tuple)):
            sub = engine_of(*x) if x else NUMPY
            if sub is CASADI:
                return CASADI
            if sub is SYMPY:
                found = SYMPY
    return found


__all__ = ["Engine", "SympyEngine", "NumpyEngine", "CasadiEngine", "SYMPY", "NUMPY", "CASADI",
           "engine_of", "sympy_to_casadi"]
