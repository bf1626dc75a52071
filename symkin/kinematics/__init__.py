"""Forward kinematics, Jacobians, singularities, manipulability and statics.

Written once against :mod:`symkin.engines`: each function takes a :class:`Chain` (the
robot's constants converted into one engine) and joint vectors of that engine.

Frames (docs/conventions.md), all Jacobians 6 x n with rows ``[v; w]``:

* ``base``  -- velocity of the tool origin and angular velocity, in world axes
  (Spong's geometric Jacobian; Pinocchio ``LOCAL_WORLD_ALIGNED``);
* ``space`` -- the spatial Jacobian ``J_s`` of the product of exponentials (Pinocchio ``WORLD``);
* ``body``  -- the body Jacobian ``J_b``, in tool axes (Pinocchio ``LOCAL``).
"""
from __future__ import annotations

from .chain import Chain, ChainLink, EulerConvention, Frame, compile_chain
from .forward import (body_poses, forward_kinematics, frame_pose, frames, joint_motion, poe_forward_kinematics,
                      screw_axes, space_twists)
from .jacobians import (analytic_jacobian, change_point, jacobian, jacobian_derivative, joint_torques,
                        link_jacobians, manipulability, space_jacobian_of, time_derivative)
from .singularities import (first_harmonic, jacobian_determinant, reduced_jacobian, singular_configurations,
                            singular_plane, task_rows)

__all__ = ["Chain", "ChainLink", "EulerConvention", "Frame", "compile_chain", "forward_kinematics", "frames",
           "joint_motion", "poe_forward_kinematics", "screw_axes", "analytic_jacobian", "change_point",
           "jacobian", "jacobian_derivative", "joint_torques", "link_jacobians", "manipulability",
           "space_jacobian_of", "space_twists", "time_derivative", "body_poses", "frame_pose", "first_harmonic", "jacobian_determinant",
           "reduced_jacobian", "singular_configurations", "singular_plane", "task_rows"]
