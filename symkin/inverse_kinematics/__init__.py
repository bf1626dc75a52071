"""Inverse kinematics: ``symkin.ik(robot, T_target, q0=None, method=...)`` -> :class:`IKResult`.

* :mod:`~symkin.inverse_kinematics.solver` -- ``solve`` (``symkin.ik``): the method dispatch,
  the fast path ``lm`` with restarts and ``ipopt``;
* :mod:`~symkin.inverse_kinematics.compiled` -- the damped-least-squares step as one CasADi SX
  graph (what ``backend="c"`` and ``symkin export --functions ik`` compile);
* :mod:`~symkin.inverse_kinematics.nlp` -- the IPOPT nonlinear programs;
* :mod:`~symkin.inverse_kinematics.textbook` -- ``newton``, ``pinv``, ``transpose``, ``dls``;
* :mod:`~symkin.inverse_kinematics.analytic` -- the closed forms of the planar arms;
* :mod:`~symkin.inverse_kinematics.closed_form` -- every solution from the geometry of the axes
  (``symkin.ik_all``), one subpackage with its three backends;
* :mod:`~symkin.inverse_kinematics.problem` -- what they share (result, checks, limits, restarts);
* :mod:`~symkin.inverse_kinematics.task` -- task masks, and what an arm can match of a full pose.
"""
from __future__ import annotations

from ..choices import Runtime

__all__ = ["IKResult", "IKMethod", "Runtime", "check_target", "check_seed",
           "midpoint", "within_limits", "DEFAULT_TOLERANCE", "DEFAULT_TIME_BUDGET"]


def __getattr__(name):
    """The names of :mod:`.problem`, imported on first use (PEP 562): ``import symkin`` reaches
    :mod:`.c_solver` through this package and must not pay for NumPy."""
    if name in __all__:
        from . import problem
        return getattr(problem, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
