"""Dynamics: ``M(q) qdd + C(q, qd) qd + g(q) + friction(qd) = tau``.

* :mod:`~symkin.dynamics.lagrange` -- Euler-Lagrange from the link COM Jacobians (the textbook truth);
* :mod:`~symkin.dynamics.recursive` -- RNEA, CRBA, the Coriolis matrix and ABA over
  :mod:`~symkin.dynamics.tree` with the spatial algebra of :mod:`~symkin.dynamics.spatial`;
* :mod:`~symkin.dynamics.builders` -- the CasADi functions (``robot.function("M")``, ...) and the
  symbolic (SymPy) quantities of a robot.
"""
from __future__ import annotations

from .builders import (Method, forward_dynamics, inverse_dynamics, lagrangian_sx, lagrangian_sympy, mass_matrix,
                       symbolic, tree_sx)

__all__ = ["Method", "forward_dynamics", "inverse_dynamics", "lagrangian_sx", "lagrangian_sympy", "mass_matrix",
           "symbolic", "tree_sx"]
