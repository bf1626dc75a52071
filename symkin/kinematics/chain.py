"""A robot's constants converted into one engine (:class:`Chain`), and the frame choices."""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..choices import Choice
from ..engines import SYMPY, Engine
from ..errors import SpecError
from ..symbolic import as_expr


class Frame(Choice):
    BASE = "base"
    SPACE = "space"
    BODY = "body"

    @classmethod
    def what(cls):
        return "Jacobian frame"


class EulerConvention(Choice):
    ZYZ = "zyz"
    RPY = "rpy"

    @classmethod
    def what(cls):
        return "Euler-angle convention"


@dataclass
class ChainLink:
    mass: object
    com: object       # 3x1 in the link frame
    inertia: object   # 3x3 about the COM, link axes


@dataclass
class Chain:
    """A robot's constants in one engine (see :func:`compile_chain`)."""
    E: Engine
    n: int
    types: list
    pre: list
    twist: list
    post: list
    base: object
    tool: object
    gravity: object
    links: list
    motor_inertia: list
    gear_ratio: list
    viscous: list
    coulomb: list


def compile_chain(robot, E: Engine, symbols: dict | None = None, numeric: bool = False) -> Chain:
    """Convert the robot's SymPy constants into engine ``E``.

    ``symbols`` maps SymPy parameter symbols to engine values (CasADi); with
    ``numeric=True`` the spec's parameter values are substituted first (SymPy then
    keeps only the parameters without a value symbolic).
    """
    subs = robot.parameter_values if (numeric or E is not SYMPY) else {}

    def conv(x, where):
        x = as_expr(x) if not isinstance(x, sp.MatrixBase) else x
        if subs:
            orig, x = x, x.subs(subs)
            _check_real(orig, x, where, subs)
        return E.const(x, symbols)

    js = robot.joints
    return Chain(
        E=E, n=len(js), types=[j.type for j in js],
        pre=[conv(j.pre, f"joint {j.name!r}") for j in js], twist=[conv(j.twist, f"joint {j.name!r}") for j in js],
        post=[conv(j.post, f"joint {j.name!r}") for j in js],
        base=conv(robot.base, "base"), tool=conv(robot.tool, "tool"), gravity=conv(robot.gravity, "gravity"),
        links=[ChainLink(conv(j.link.mass, f"link of joint {j.name!r}"), conv(j.link.com, f"link of joint {j.name!r}"),
                         conv(j.link.inertia, f"link of joint {j.name!r}")) for j in js],
        motor_inertia=[conv(j.motor_inertia, f"motor of joint {j.name!r}") for j in js],
        gear_ratio=[conv(j.gear_ratio, f"motor of joint {j.name!r}") for j in js],
        viscous=[conv(j.viscous, f"friction of joint {j.name!r}") for j in js],
        coulomb=[conv(j.coulomb, f"friction of joint {j.name!r}") for j in js],
    )


def _check_real(orig, x, where, subs):
    """A constant whose parameters have values must come out a real, finite number."""
    pairs = zip(orig, x) if isinstance(x, sp.MatrixBase) else [(orig, x)]
    for o, e in pairs:
        if not e.is_number or e.is_extended_real and e.is_finite:
            continue
        z = complex(e) if not e.has(sp.zoo, sp.nan, sp.oo, -sp.oo) else complex("nan")
        if z.imag == 0 and abs(z.real) < float("inf"):
            continue
        used = ", ".join(f"{k} = {float(subs[k]):g}" for k in sorted(o.free_symbols & set(subs), key=str))
        raise SpecError(f"{where}: {o} is {e} with {used}, not a real finite number")
