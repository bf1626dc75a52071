"""Trajectory optimisation over symkin's dynamics (``symkin plan``).

``plan(robot, start, goal, ...)`` returns a :class:`Trajectory`: a minimum-torque or minimum-time
point-to-point motion within the joint position, velocity and torque limits, found by direct multiple
shooting (RK4 of symkin's forward dynamics, torques held on each interval, imposed as inverse dynamics at the RK4 stages) and IPOPT; the
constraint Jacobian comes from the exported ``rnea_derivatives`` (:mod:`.dynamics`). See
:mod:`.planner` for the transcription, and ``docs/optimal_control.md``.

    >>> import symkin
    >>> from symkin.optimal_control import plan
    >>> traj = plan(symkin.load("panda"), start=q0, goal=q1, duration=2.0, intervals=50)
    >>> traj.success, traj.tau.shape          # (True, (51, 7))
"""
from ..choices import Runtime
from .dynamics import point_functions
from .planner import PlanError, default_duration, plan, quintic
from .trajectory import Trajectory

__all__ = ["plan", "Trajectory", "PlanError", "Runtime", "point_functions", "default_duration", "quintic"]
