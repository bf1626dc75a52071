"""symkin: symbolic kinematics and dynamics of serial manipulators.

>>> import symkin
>>> robot = symkin.load("planar2r")
>>> robot.forward_kinematics()        # SymPy 4x4, T_world_tool(q)
>>> robot.function("jacobian")        # CasADi Function, J_base(q)

The names below are imported on first use (PEP 562), so ``import symkin`` and the command line's
``symkin --help`` do not pay for SymPy and CasADi until a robot is loaded.
"""
from __future__ import annotations

import importlib

from .inverse_kinematics import c_solver as _compiled_ik_door
from .version import __version__


def _compiled_ik(robot):
    from .codegen.ik import compiled_ik
    return compiled_ik(robot)


def _compiled_multi_ik(robot, targets, fixed, max_step):
    from .codegen.ik_multi import compiled_multi_ik
    return compiled_multi_ik(robot, targets, fixed, max_step)


def _have_compiler() -> bool:
    from .toolchain import find_compiler
    return find_compiler() is not None


# symkin.ik(robot, ..., backend="c") runs the C that code generation writes and builds: handed to the
# IK solver here, where both are in reach (code generation depends on the IK package, not back)
_compiled_ik_door.provide(_compiled_ik, _have_compiler, _compiled_multi_ik)


def _compiled_batch(robot, function, name, extra=""):
    from .codegen.kernel_library import compiled_batch
    return compiled_batch(robot, function, name, extra)


# the streamed identification's regressor kernel, written and built by code generation (which
# depends on the identification package, not back)
from .identification import compiled_kernel as _kernel_door  # noqa: E402
_kernel_door.provide(_compiled_batch)


#: public name -> (module, attribute), imported when first asked for
_LAZY = {
    "load": ("symkin.io.load", "load"),
    "builtin_names": ("symkin.io.load", "builtin_names"),
    "Robot": ("symkin.robot", "Robot"),
    "RobotModel": ("symkin.model", "RobotModel"),
    "Joint": ("symkin.model", "Joint"),
    "JointType": ("symkin.model", "JointType"),
    "Inertial": ("symkin.model", "Inertial"),
    "Convention": ("symkin.model", "Convention"),
    "SpecError": ("symkin.errors", "SpecError"),
    "batch": ("symkin.batch", None),             # the module: symkin.batch.evaluate(robot, name, dataset)
}

__all__ = ["load", "builtin_names", "Robot", "RobotModel", "Joint", "JointType", "Inertial", "Convention",
           "SpecError", "ik", "ik_all", "check_model", "assemble", "__version__"]


def __getattr__(name):
    try:
        module, attribute = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'symkin' has no attribute {name!r}") from None
    value = importlib.import_module(module)
    value = value if attribute is None else getattr(value, attribute)
    globals()[name] = value          # later lookups are plain attribute reads
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


def ik(robot, target, q0=None, weights=None, fixed=None, **options):
    """Inverse kinematics; see :func:`symkin.inverse_kinematics.solver.solve`. A dict of frame targets
    ``{frame: pose_or_position}`` (with ``weights`` and ``fixed`` frames) is solved by
    :func:`symkin.inverse_kinematics.multi.solve_targets`, and so is the tool target of a robot with
    multi-DoF joints (a floating base)."""
    if not isinstance(target, dict) and robot.multi_dof and len(robot.tips) == 1:
        target = {robot.tips[0]: target}      # a floating robot's tool: the whole-body solver
    if isinstance(target, dict) or fixed:
        from .inverse_kinematics.multi import solve_targets
        return solve_targets(robot, dict(target or {}), q0=q0, weights=weights, fixed=fixed or (), **options)
    if weights is not None:
        raise ValueError("weights go with a dict of frame targets")
    from .inverse_kinematics.solver import solve
    return solve(robot, target, q0=q0, **options)


def ik_all(robot, target, free=None, within_limits=False, **options):
    """Every closed-form IK solution; see :func:`symkin.inverse_kinematics.closed_form.ik_all`."""
    from .inverse_kinematics.closed_form import ik_all as solve_all
    return solve_all(robot, target, free=free, within_limits=within_limits, **options)


def check_model(robot, samples=20, seed=0):
    """The model's identities at random states; see :func:`symkin.checks.check_model`."""
    from .checks import check_model as run
    return run(robot, samples=samples, seed=seed)


def assemble(robot, q_independent, seed=None, **options):
    """The full joint vector of a closed mechanism from its independent coordinates (Newton's method,
    the branch chosen by ``seed``); see :func:`symkin.constraints.assemble.assemble`."""
    from .constraints.assemble import assemble as run
    return run(robot, q_independent, seed=seed, **options)
