"""Settings as enums, not magic strings: each accepts its member or its (case-insensitive) value."""
from __future__ import annotations

import enum

from .suggest import did_you_mean


class Choice(str, enum.Enum):
    """A string enum with :meth:`parse`; subclasses name themselves in :meth:`what`."""

    @classmethod
    def what(cls) -> str:
        return cls.__name__

    @classmethod
    def hint(cls) -> str:
        return ", ".join(m.value for m in cls)

    @classmethod
    def parse(cls, value):
        if isinstance(value, cls):
            return value
        try:
            return cls(str(value).lower())
        except ValueError:
            hint = did_you_mean(value, [m.value for m in cls])
            raise ValueError(f"unknown {cls.what()} {value!r}{hint} (pick one of {cls.hint()})") from None


class Runtime(Choice):
    """Where the numeric functions of a solve run (``backend=`` of ``symkin.ik`` and
    ``symkin.optimal_control.planner.plan``)."""
    AUTO = "auto"       # C when a compiler is available (compiled once, cached on disk), else CasADi
    CASADI = "casadi"   # CasADi's virtual machine, no compiler needed
    C = "c"             # the generated C, compiled once per robot (needs a C compiler)

    @classmethod
    def what(cls):
        return "backend"
