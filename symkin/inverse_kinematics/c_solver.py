"""The one door through which the IK solver gets its compiled C (``backend="c"``).

The C of the solver is written and built by code generation (:func:`symkin.codegen.ik.compiled_ik`:
the damped-least-squares step from CasADi's code generator, the loop from a template, compiled once
with :func:`symkin.toolchain.build_cached`). Code generation depends on this package (the
step it compiles is :func:`symkin.inverse_kinematics.compiled.step_function`), so this package does
not import it back: ``symkin`` itself (its ``__init__``, which composes the packages) hands the builder
in with :func:`provide` when it is imported. :func:`solver` is all the IK solver calls;
:func:`multi_solver` is the same door for the compiled descent of multi-target IK
(:func:`symkin.codegen.ik_multi.compiled_multi_ik`). This module
imports nothing, so that ``import symkin`` stays light.
"""
from __future__ import annotations

from typing import Callable

_PROVIDER: list = []


def provide(build: Callable, available: Callable[[], bool], build_multi: Callable | None = None) -> None:
    """Set where the compiled solver comes from: ``build(robot)`` gives the ctypes-backed solver
    (cached on the robot; ``RuntimeError``/``OSError`` when the C does not build), ``available()``
    says whether a C compiler is there at all, ``build_multi(robot, targets, fixed, max_step)`` gives
    the compiled descent of multi-target IK (:mod:`symkin.inverse_kinematics.multi`)."""
    _PROVIDER[:] = [(build, available, build_multi)]


def _provider():
    if not _PROVIDER:
        raise RuntimeError("backend 'c': no compiled IK is provided (import symkin provides it)")
    return _PROVIDER[0]


def available() -> bool:
    """True when a C compiler is found (``backend="auto"`` then tries the compiled solver)."""
    return bool(_PROVIDER) and _PROVIDER[0][1]()


def solver(robot):
    """The compiled C solver of ``robot`` (built once, cached on disk and on the robot)."""
    build = _provider()[0]
    return build(robot)


def multi_solver(robot, targets, fixed, max_step):
    """The compiled descent of multi-target IK for these target and fixed frames (built once, cached
    on disk and on the robot); ``RuntimeError`` when none is provided or it does not build."""
    build = _provider()[2]
    if build is None:
        raise RuntimeError("backend 'c': no compiled multi-target IK is provided (import symkin provides it)")
    return build(robot, targets, fixed, max_step)
