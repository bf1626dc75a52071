"""Exported closed-form IK: ``NAME_ik_all``, every solution in C with no Python at run time.

:func:`render_ik_all` gives the texts for ``symkin export ROBOT --functions ...,ik_all``:

* ``c``  -- ``NAME_ik_all.c``, a translation unit of its own (``templates/ik_all.c.j2``): the
  solution steps of :mod:`symkin.inverse_kinematics.closed_form`, written by :class:`~symkin.inverse_kinematics.closed_form.c_backend.CBackend` as straight-line
  C with the arm's constants baked in (the same subproblem code the Python solver runs, so the
  two give the same solutions in the same order), and the bookkeeping of every solution
  (angles wrapped into ``(-pi, pi]`` or shifted by ``2 pi`` into the limits, duplicates merged);
* ``h``  -- the declarations for ``NAME.h`` (``templates/ik_all.h.j2``);
* ``py`` -- the ctypes fallback of ``NAME.ik_all(T)`` for ``NAME.py`` (``templates/ik_all.py.j2``);
  the CPython extension calls the C directly.

The C signature is ``int NAME_ik_all(const double T[16], double q[8 * n])`` (``T`` row-major,
rows of ``n`` joint values, the number of solutions returned, -1 for a target that is not a
finite rigid transform), with ``const double free[k]`` before ``q`` for an arm whose closed
form needs ``k`` joints given (a 7-DoF arm), and ``NAME_ik_all_batch``.

Geometry that is parallel or concurrent only to within its rounding (a URDF) gets a Newton step
per solution (``NAME_fk``, ``NAME_jacobian_body``) when that rounding exceeds
:data:`POLISH_ABOVE`; arms with fewer joints than pose equations (planar, SCARA) check each
candidate with ``NAME_fk``.
"""
from __future__ import annotations

import math

from ..errors import UserError
from .catalog import fragment
from ..inverse_kinematics.closed_form.c_backend import CBackend, CVal

#: the geometry's deviation from the exact structure above which the C polishes each solution
POLISH_ABOVE = 1e-10
#: a candidate of an over-determined arm counts when both errors are below this (m, rad)
CHECK_TOLERANCE = 1e-9
MAX_SOLUTIONS = 8


# ----------------------------------------------------------------------------
# the export


def free_joint_choice(robot):
    """The joints an export of ``ik_all`` leaves as inputs: none for a 6-joint arm; for an arm
    with ``n > 6`` the last (else the first) joints whose values make a closed form."""
    from ..inverse_kinematics.closed_form import NoClosedFormError, analyze
    n = robot.n
    if n <= 6:
        return ()
    if n > 7:
        raise UserError(f"--functions ik_all: {robot.name} has {n} joints; the export gives one joint as an "
                        f"input (7 joints at most)")
    reasons = []
    for k in (n - 1, 0):
        name = robot.joint_names[k]
        try:
            analyze(robot, {name: 0.0})
            return (k,)
        except NoClosedFormError as exc:
            reasons.append(str(exc))
    raise UserError(f"--functions ik_all: {robot.name} has 7 joints and neither its last nor its first joint "
                    f"given leaves a closed form ({reasons[0]})")


@fragment("ik_all", summary="NAME_ik_all(T, q): every closed-form IK solution in C (up to 8), and NAME.ik_all in Python")
def render_ik_all(robot, name: str | None = None) -> dict:
    """``dict(c=..., h=..., py=..., needs=[...])`` for ``robot``; ``needs``: the exported functions the C calls."""
    from ..version import __version__
    from ..inverse_kinematics.closed_form import NoClosedFormError, analyze
    from ..inverse_kinematics.closed_form.geometry import reduce_target
    from ..inverse_kinematics.closed_form.steps import run
    from ..inverse_kinematics.closed_form.subproblems import matmul, matvec, sub, transpose
    from .render import render
    name = name or robot.name
    free = free_joint_choice(robot)
    try:
        a = analyze(robot, {robot.joint_names[k]: 0.0 for k in free})
    except NoClosedFormError as exc:
        raise UserError(f"--functions ik_all: {exc}") from None
    except ValueError as exc:
        raise UserError(f"--functions ik_all: {exc}") from None
    if not a.static:   # pragma: no cover - free_joint_choice gives the first or the last joint
        raise UserError("--functions ik_all: the given joint must be the first or the last of the chain")
    check = a.plan.overdetermined
    # Newton steps need a square Jacobian (six solved joints); an over-determined arm is checked instead
    polish = a.deviation > POLISH_ABOVE and robot.n - len(free) == 6
    B = CBackend(f"{name}_ik_all_push_(q, count, sol, @NOTES@{', T' if (polish or check) else ''})")
    T = [[CVal(B, f"T[{4 * r + c}]") for c in range(3)] for r in range(3)]
    p_t = tuple(CVal(B, f"T[{4 * r + 3}]") for r in range(3))
    R_t = tuple(tuple(row) for row in T)
    R_g = matmul(R_t, transpose(a.R_M))
    p_g = sub(p_t, matvec(R_g, a.p_M))
    for i, k in enumerate(free):
        B.emit(f"sol[{k}] = free[{i}];")
    R, p = reduce_target(B, a.full_axes, {k: CVal(B, f"free[{i}]") for i, k in enumerate(free)}, R_g, p_g)
    run(B, a.plan, a.constants, R, p)
    body = B.body()
    n = robot.n
    joints = []
    for i, j in enumerate(robot.coordinates):
        lo, hi = robot.lower[i], robot.upper[i]
        joints.append(dict(index=i, revolute=j.type.value != "prismatic", lower=lo, upper=hi,
                           shift=j.type.value != "prismatic" and not (lo <= -math.pi and hi >= math.pi)))
    ctx = dict(name=name, joints=joints, robot_name=robot.name, spec_hash=robot.spec_hash, version=__version__, n=n,
               max_solutions=MAX_SOLUTIONS, family=a.family, description=a.plan.description,
               joint_names=list(robot.joint_names), lower=robot.lower, upper=robot.upper,
               revolute=[0 if j.type.value == "prismatic" else 1 for j in robot.coordinates],
               free=list(free), free_names=[robot.joint_names[k] for k in free], body=body,
               polish=polish, check=check, check_tolerance=CHECK_TOLERANCE, deviation=a.deviation,
               solve_idx=[i for i in range(n) if i not in free], duplicate_tol=_duplicate_tol())
    needs = (["fk"] if (polish or check) else []) + (["jacobian"] if polish else [])
    return {"c": render("ik_all.c.j2", "c", **ctx), "h": _fragment("ik_all.h.j2", ctx),
            "py": _fragment("ik_all.py.j2", ctx), "needs": needs, "n_free": len(free), "max": MAX_SOLUTIONS}


def _duplicate_tol():
    from ..inverse_kinematics.closed_form import DUPLICATE_TOL
    return DUPLICATE_TOL


def _fragment(template, ctx):
    from .render import environment
    return environment().get_template(template).render(**ctx).rstrip("\n")
