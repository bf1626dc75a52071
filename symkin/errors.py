"""symkin's error types: one place, imported by every layer (the CLI prints them as one ``error:`` line).

* :class:`SpecError` -- a robot description (spec, URDF, ...) or a value in it is wrong; the message
  names the field (``joints[1].a: unknown name 'os'``).
* :class:`InputError` -- a numeric input does not fit the robot (``--q has 3 values; the robot has 2 joints``).
* :class:`UserError` -- any other bad input from the user (a command-line option, an output path, ...).
* :class:`SpecWarning` -- a description that symkin accepts but changes or reads in a way worth saying
  (an axis normalised, a branch left out).
"""
from __future__ import annotations


class SpecError(ValueError):
    """Bad input: the message names the field and says what is wrong."""


class InputError(ValueError):
    """A numeric input that does not fit the robot."""


class UserError(Exception):
    """Bad input from the user: printed as one ``error:`` line, exit code 2."""


class SpecWarning(UserWarning):
    pass


__all__ = ["SpecError", "InputError", "UserError", "SpecWarning", "brief"]



def brief(value, limit: int = 60) -> str:
    """``repr(value)`` cut to about ``limit`` characters, for messages about user input of any size."""
    try:
        text = repr(value)
    except RecursionError:
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 4] + " ..."
