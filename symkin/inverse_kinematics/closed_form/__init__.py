"""Closed-form inverse kinematics: every solution, from the geometry of the joint axes.

* :mod:`.solve` -- :func:`analyze` (the arm's family, cached) and :func:`ik_all` (every solution,
  checked by forward kinematics, polished, wrapped into the limits); the families in its docstring;
* :mod:`.geometry` -- the joint axes of a chain and the detection of a family (:class:`~.geometry.Plan`);
* :mod:`.steps` -- the solution steps of each family, written against a backend;
* :mod:`.subproblems` -- the Paden--Kahan / IK-Geo subproblems they use, and 3-vector algebra;
* :mod:`.backend` -- :class:`Backend`, what a backend must provide (an abstract class), and
  :class:`~.backend.PolarAngles`;
* the backends: :mod:`.float_backend` (the solver's floats), :mod:`.sympy_backend` (the textbook
  derivation of ``symkin derive --ik``), :mod:`.c_backend` (the C of ``symkin export --functions ik_all``).
"""
from __future__ import annotations

from .backend import Backend
from .geometry import DUPLICATE_TOL, NoClosedFormError
from .solve import Analysis, IKSolutions, analyze, free_indices, ik_all

__all__ = ["Analysis", "Backend", "DUPLICATE_TOL", "IKSolutions", "NoClosedFormError", "analyze", "free_indices",
           "ik_all"]
