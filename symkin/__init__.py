"""symkin: symbolic kinematics and dynamics of serial manipulators.

>>> import symkin
>>> robot = symkin.load("planar2r")
>>> robot.forward_kinematics()        # SymPy 4x4, T_world_tool(q)
>>> robot.function("jacobian")        # CasADi Function, J_base(q)
"""
from .errors import SpecError
from .inverse_kinematics import c_solver as _ik_c_solver
from .io import builtin_names, load
from .model import Convention, Inertial, Joint, JointType, RobotModel
from .robot import Robot
from .version import __version__


def _compiled_ik(robot):
    from .codegen.ik import compiled_ik
    return compiled_ik(robot)


def _have_compiler() -> bool:
    from .codegen.toolchain import find_compiler
    return find_compiler() is not None


# symkin.ik(..., backend="c") runs the C that code generation writes and builds: handed to the IK
# package here, where both are in reach (code generation depends on the IK package, not back)
_ik_c_solver.provide(_compiled_ik, _have_compiler)

__all__ = ["load", "builtin_names", "Robot", "RobotModel", "Joint", "JointType", "Inertial", "Convention",
           "SpecError", "ik", "ik_all", "check_model", "__version__"]


def ik(robot, target, q0=None, **options):
    """Inverse kinematics; see :func:`symkin.inverse_kinematics.solver.solve`."""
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
