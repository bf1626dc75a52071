"""The one door through which the IK solver gets its compiled C (``backend="c"``).

The C of the solver is written and built by code generation (:func:`symkin.codegen.ik.compiled_ik`:
the damped-least-squares step from CasADi's code generator, the loop from a template, compiled once
with :func:`symkin.toolchain.build_cached`). Code generation depends on this package (the
step it compiles is :func:`symkin.inverse_kinematics.compiled.step_function`), so this package does
not import it back: ``symkin`` itself (its ``__init__``, which composes the packages) hands the builder
in with :func:`provide` when it is imported. :func:`solver` is all the IK solver calls. This module
imports nothing, so that ``import symkin`` stays light.
"""
from __future__ import annotations

from typing import Callable

_PROVIDER: list = []


def provide(build: Callable, available: Callable[[], bool]) -> None:
    """Set where the compiled solver comes from: ``build(robot)`` gives the ctypes-backed solver
    (cached on the robot; ``RuntimeError``/``OSError`` when the C does not build), ``available()``
    says whether a C compiler is there at all."""
    _PROVIDER[:] = [(build, available)]


def _provider():
    if not _PROVIDER:
        raise RuntimeError("backend 'c': no compiled IK is provided (import symkin provides it)")
    return _PROVIDER[0]


def available() -> bool:
    """True when a C compiler is found (``backend="auto"`` then tries the compiled solver)."""
    return bool(_PROVIDER) and _PROVIDER[0][1]()


def solver(robot):
    """The compiled C solver of ``robot`` (built once, cached on disk and on the robot)."""
    build, _ = _provider()
    return build(robot)
