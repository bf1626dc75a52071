"""Which functions an export contains, with their C/Python shapes and documentation.

Two kinds of entry, both named by ``--functions``:

* the exportable quantities of the table (:mod:`symkin.quantities`, ``exportable=True``): a CasADi
  Function each (one per frame for ``jacobian``, one per tip on a tree), collected by :func:`collect`;
* the *fragments* (:data:`FRAGMENTS`): functions with a renderer of their own that writes C, a header
  part and Python (``ik``, ``ik_all``), declared with :func:`fragment` where they are rendered
  (:mod:`symkin.codegen.ik`, :mod:`symkin.codegen.ik_all`; ``symkin.codegen`` imports both).

:func:`function_names` is what ``--functions`` accepts and lists in its help.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import casadi as ca

from ..dynamics.derivative_builders import aba_parts
from ..errors import UserError
from ..functions import CORE, QUANTITIES, exportable
from ..kinematics import Frame
from ..quantities import link_suffix
from ..suggest import QUANTITY_ALIASES, did_you_mean

#: the quantities every export has by default (the contract's), in the order they appear in generated files
DEFAULT_FUNCTIONS = CORE
FRAMES = tuple(f.value for f in Frame)


@dataclass(frozen=True)
class Fragment:
    """An exported function with its own renderer: ``render(robot, name) -> {"c", "h", "py"[, "needs"]}``
    (the C unit, its declarations for ``NAME.h``, the Python for ``NAME.py``, and the functions it
    calls, added to the export). ``needs``: those known before rendering."""
    name: str
    render: Callable
    summary: str
    needs: tuple = ()


#: the fragments by name, in declaration order
FRAGMENTS: dict[str, Fragment] = {}


def fragment(name, *, summary, needs=()):
    """Declare the renderer of the fragment ``name`` (see :class:`Fragment`)."""
    def deco(fn):
        FRAGMENTS[name] = Fragment(name, fn, summary, tuple(needs))
        return fn
    return deco


def function_names() -> list[str]:
    """Every name ``symkin export --functions`` accepts: the exportable quantities, then the fragments."""
    return exportable() + [k for k in FRAGMENTS if k not in QUANTITIES]


def summary(quantity: str, frame: str | None = None) -> str:
    """The one-line documentation of an exported function, from the quantity table."""
    text = QUANTITIES[quantity].summary
    if frame is not None and quantity == "jacobian":
        text = f"J_{Frame.parse(frame).value}(q): 6 x n, {Frame.parse(frame).describe()}"
    elif frame is not None:
        text = f"{text}; frame {Frame.parse(frame).value}: {Frame.parse(frame).describe()}"
    return text


@dataclass(frozen=True)
class Output:
    """One output of an exported function: its name and shape (``(rows, cols)``, or ``(n,)`` for a vector)."""
    name: str
    shape: tuple

    @property
    def size(self) -> int:
        size = 1
        for d in self.shape:
            size *= d
        return size

    @property
    def rows(self) -> int:
        return self.shape[0]

    @property
    def cols(self) -> int:
        return self.shape[1] if len(self.shape) == 2 else 1

    @property
    def vector(self) -> bool:
        return len(self.shape) == 1


@dataclass(frozen=True)
class Exported:
    """One exported function: ``key`` names it in C (``<prefix><key>``) and Python. It has one output
    or several (``rnea_derivatives``: ``dtau_dq, dtau_dqd, M``); ``out_name``, ``out_shape``, ... describe
    the first."""
    key: str                 # fk, jacobian_base, ..., M, C, g, tau, qdd, rnea_derivatives, ...
    quantity: str            # the registry name: fk, jacobian, M, ...
    function: ca.Function    # the registry's CasADi function (CasADi's column-major convention)
    in_names: tuple
    in_sizes: tuple          # n for q, qd, qdd, tau; the number of free parameters for p
    outputs: tuple           # of Output, in the function's order
    summary: str
    #: None, or what builds :attr:`minv_parts` when the C writer first asks for it (the other targets never
    #: do: a JAX or PyTorch export does not build the C-only parts)
    parts_builder: Callable | None = None

    @cached_property
    def minv_parts(self) -> ca.Function | None:
        """For the C target, None or ``(q, ...) -> (X_1, X_2, Minv)``: the outputs are ``(-Minv X_1, -Minv X_2,
        Minv)`` (``aba_derivatives``, :func:`~symkin.dynamics.derivative_builders.aba_parts`); the C computes the
        two products in a loop of its own (:meth:`c_parts_function`, templates/c_source.c.j2). Built on first
        use, from :attr:`parts_builder`."""
        return None if self.parts_builder is None else self.parts_builder()

    @property
    def n_in(self) -> int:
        return len(self.in_names)

    @property
    def n_out(self) -> int:
        return len(self.outputs)

    @property
    def out_name(self) -> str:
        return self.outputs[0].name

    @property
    def out_shape(self) -> tuple:
        return self.outputs[0].shape

    @property
    def out_size(self) -> int:
        return self.outputs[0].size

    @property
    def rows(self) -> int:
        return self.outputs[0].rows

    @property
    def cols(self) -> int:
        return self.outputs[0].cols

    def c_function(self, name: str) -> ca.Function:
        """The function as the C code computes it: dense outputs, stored row-major (C order).

        CasADi stores matrices column-major; transposing the SX expression before code
        generation is free (a re-indexing) and gives NumPy's default order.
        """
        f = self.function
        x = f.sx_in()
        out = f(*x)
        if not isinstance(out, (list, tuple)):
            out = [out]
        return ca.Function(name, x, [ca.densify(o.T) for o in out], list(self.in_names),
                           [o.name for o in self.outputs])


    def c_parts_function(self, name: str) -> ca.Function:
        """The C code's function of an export with :attr:`minv_parts`: ``X_1`` and ``X_2`` sparse (their
        structural nonzeros in CasADi's column-major order, which the C product loop walks column by column),
        ``Minv`` dense and row-major as in :meth:`c_function`."""
        g = self.minv_parts
        x = g.sx_in()
        X1, X2, Mi = g(*x)
        return ca.Function(name, x, [ca.sparsify(X1), ca.sparsify(X2), ca.densify(Mi.T)], list(self.in_names),
                           ["X_1", "X_2", self.outputs[2].name])


#: quantities whose C evaluates parts and then products of M^-1 (see :attr:`Exported.minv_parts`)
C_PARTS = {"aba_derivatives": aba_parts}


def collect(robot, functions, allow_params=False) -> list[Exported]:
    """The exported functions for ``functions`` (registry names; ``jacobian`` gives three frames).

    ``allow_params``: functions may keep the free parameters as their last input ``p``.
    """
    out = []
    # a robot with several tips exports the frame quantities once per tip: NAME_fk_<tip>, ...
    tips = [None] if len(robot.tips) == 1 else list(robot.tips)
    named = {}
    for tip in (tips if len(tips) > 1 else []):          # tips whose names give one identifier
        other = named.setdefault(link_suffix(robot, tip), tip)
        if other != tip:
            raise UserError(f"tips {other!r} and {tip!r} give the exported functions one name "
                            f"({robot.name}_fk{link_suffix(robot, tip)}, ...: link names as identifiers); "
                            f"rename one of the links, or choose the tips with --tip")
    for quantity in functions:
        if quantity in FRAGMENTS:
            continue
        if quantity not in QUANTITIES or not QUANTITIES[quantity].exportable:
            hint = did_you_mean(quantity, function_names(), QUANTITY_ALIASES)
            raise UserError(f"--functions: unknown function {quantity!r}{hint} "
                            f"(functions: {', '.join(function_names())})")
        per_link = "link" in QUANTITIES[quantity].options
        for tip in (tips if per_link else [None]):
            link = {} if tip is None else {"link": tip}
            suffix = "" if tip is None else link_suffix(robot, tip)
            if "frame" in QUANTITIES[quantity].options:      # jacobian, jacobian_dot: one function per frame
                for frame in FRAMES:
                    out.append(_one(robot, quantity, f"{quantity}_{frame}{suffix}", allow_params, frame=frame, **link))
            elif "friction" in QUANTITIES[quantity].options:
                out.append(_one(robot, quantity, quantity + suffix, allow_params, friction=True, **link))
            else:
                out.append(_one(robot, quantity, quantity + suffix, allow_params, **link))
    return out


def _one(robot, quantity, key, allow_params=False, **opts) -> Exported:
    try:
        f = robot.function(quantity, **opts)
    except ValueError as exc:
        raise UserError(f"function {quantity!r} is not available for {robot.name}: {exc}") from None
    except TypeError as exc:   # a builder that does not (yet) take an option such as friction=
        raise UserError(f"function {quantity!r} cannot be built with {opts}: {exc}") from None
    for i in range(f.n_in()):
        if allow_params and f.name_in(i) == "p":
            continue
        n = robot.nq if f.name_in(i) in ("q", "q1") else robot.n    # configurations nq, velocities nv
        if f.size_in(i) != (n, 1):
            raise UserError(f"function {quantity!r}: input {f.name_in(i)!r} has shape {f.size_in(i)}, "
                            f"expected ({n}, 1)")
    vector = QUANTITIES[quantity].vector
    outputs = []
    for k in range(f.n_out()):
        rows, cols = f.size_out(k)
        outputs.append(Output(f.name_out(k), (rows,) if (vector and cols == 1) else (rows, cols)))
    sizes = tuple(f.size1_in(i) for i in range(f.n_in()))
    text = summary(quantity, opts.get("frame"))
    if opts.get("link"):
        text += f" (link {opts['link']})"
    parts = (lambda: C_PARTS[quantity](robot, **opts)) if quantity in C_PARTS else None    # built when the C needs it
    return Exported(key, quantity, f, tuple(f.name_in()), sizes, tuple(outputs), text, parts)
