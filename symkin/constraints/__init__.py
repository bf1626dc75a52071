"""Closed kinematic loops and contacts: holonomic constraints between frames, on top of the tree model.

* :mod:`.model` -- :class:`Constraint` (``point``, ``pose``, ``joint``), the data in ``robot.constraints``;
* :mod:`.sources` -- from a spec's ``constraints:``, from ``symkin.load(..., contacts=[...])``;
* :mod:`.mjcf` -- from MJCF ``<equality>``, and what of an MJCF file symkin does not model;
* :mod:`.kinematics` -- ``phi(q)``, ``Phi_q``, ``gamma`` against the engines;
* :mod:`.coordinates` -- the checks (frames, redundant rows) and the independent coordinates;
* :mod:`.assemble` -- :func:`assemble`, Newton's method from the independent coordinates;
* :mod:`.builders` -- the CasADi functions: constrained ``qdd``, ``constraint_forces``, the reduced model;
* :mod:`.closed_form` -- Freudenstein's four-bar equation, the Delta robot's IK and FK.
"""
from .model import Constraint

__all__ = ["Constraint"]
