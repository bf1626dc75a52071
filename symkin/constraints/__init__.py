"""Closed kinematic loops and contacts: holonomic constraints between frames, on top of the tree model.

* :mod:`.model` -- :class:`Constraint` (``point``, ``pose``, ``joint``), the data in ``robot.constraints``;
* :mod:`.kinematics` -- ``phi(q)``, ``Phi_q``, ``gamma`` against the engines;
* :mod:`.coordinates` -- the checks (frames, redundant rows) and the independent coordinates;
* :mod:`.assemble` -- :func:`assemble`, Newton's method from the independent coordinates;
* :mod:`.builders` -- the CasADi functions: constrained ``qdd``, ``constraint_forces``, the reduced model;
* :mod:`.reduced` -- ``S`` and ``M_r`` in SymPy (the adjugate of ``Phi_d``: small mechanisms);
* :mod:`.closed_form` -- Freudenstein's four-bar equation, the Delta robot's IK and FK.

Read from the descriptions by :mod:`symkin.io.constraint_sources` (a spec's ``constraints:``,
``symkin.load(..., contacts=[...])``) and :mod:`symkin.io.mjcf_equalities` (MJCF ``<equality>``, and
what of an MJCF file symkin does not model); printed by :mod:`symkin.report.closed_loops`.
"""
from .model import Constraint

__all__ = ["Constraint"]
