"""Straight-line array code of a CasADi SX function, for the JAX and PyTorch targets.

:func:`translate` walks the SX algorithm the C is generated from (``f.n_instructions()``,
``f.instruction_id(k)``, ``instruction_input/output/constant``: one Python variable ``w<k>`` per
work-vector slot ``@k``) and writes every instruction as one elementwise array operation on
arrays of the batch shape, in CasADi's order: ``w3 = jnp.sin(w0)``. An input of shape ``(..., n)``
is split into its entries once, where the function first reads it (``q_c = _columns(q)``, the
module's ``jnp.unstack``/``torch.unbind`` along the last axis: one library call where ``n``
slices ``q[..., i]`` were ``n``, ~0.4 ms each for un-jitted JAX), and an entry is ``q_c[i]``; the entries of an output are stacked along a last
axis and reshaped to ``(..., rows, cols)`` (row-major, the C order of :meth:`Exported.c_function`).
Constants are Python float literals written into the operations that use them (so a float32
input stays float32), and an operation whose operands are all constant is folded here, in
double precision, as CasADi folds them. A value that divides several times is inverted once
(``r3_1 = _recip(w3)``) and the divisions become multiplications (:func:`_divisor_uses`); in JAX
every division by a value that is not a constant is a multiplication by the module's ``_recip``
(Newton's method under tracing: XLA:CPU ends a fusion at each division, and fuses multiplications
into the function). There are no Python loops and no CasADi at run time:
``jax.jit`` and ``torch.compile`` see one flat graph of elementwise operations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

from .operations import INFIX

#: backend -> (module alias in the generated code, {op: expression format})
_COMMON = {
    **INFIX,
    ca.OP_INV: "1.0 / {a}",
    ca.OP_POW: "{a} ** {b}",
    ca.OP_CONSTPOW: "{a} ** {b}",
    ca.OP_LT: "({a} < {b}).{cast}",
    ca.OP_LE: "({a} <= {b}).{cast}",
    ca.OP_EQ: "({a} == {b}).{cast}",
    ca.OP_NE: "({a} != {b}).{cast}",
    ca.OP_NOT: "({a} == 0).{cast}",
    ca.OP_AND: "(({a} != 0) & ({b} != 0)).{cast}",
    ca.OP_OR: "(({a} != 0) | ({b} != 0)).{cast}",
}
_UNARY = {
    ca.OP_TAN: "tan", ca.OP_EXP: "exp", ca.OP_LOG: "log",
    ca.OP_FABS: "abs", ca.OP_SIGN: "sign", ca.OP_FLOOR: "floor", ca.OP_CEIL: "ceil", ca.OP_SINH: "sinh",
    ca.OP_COSH: "cosh", ca.OP_TANH: "tanh", ca.OP_LOG1P: "log1p", ca.OP_EXPM1: "expm1",
}
#: op -> {backend: function name} where the two libraries name it differently
_UNARY_NAMED = {
    ca.OP_ASIN: {"jax": "arcsin", "torch": "asin"}, ca.OP_ACOS: {"jax": "arccos", "torch": "acos"},
    ca.OP_ATAN: {"jax": "arctan", "torch": "atan"}, ca.OP_ASINH: {"jax": "arcsinh", "torch": "asinh"},
    ca.OP_ACOSH: {"jax": "arccosh", "torch": "acosh"}, ca.OP_ATANH: {"jax": "arctanh", "torch": "atanh"},
    ca.OP_ERF: {"jax": "_erf", "torch": "_erf"},          # defined by the module
    # JAX: the module's float64 sine and cosine, which XLA:CPU vectorises with the function (its own are calls)
    ca.OP_SIN: {"jax": "_sin", "torch": "sin"}, ca.OP_COS: {"jax": "_cos", "torch": "cos"},
    # sqrt with a zero derivative at 0 (defined by the module): the norm |w| in the exp and log maps is
    # a sqrt of a sum of squares used only in a branch its guard discards at 0, and 0 * sqrt'(0) = 0 * inf
    # would make every reverse-mode gradient through integrate(q, 0) NaN
    ca.OP_SQRT: {"jax": "_sqrt", "torch": "_sqrt"},
}
_BINARY_NAMED = {
    ca.OP_ATAN2: {"jax": "arctan2", "torch": "atan2"}, ca.OP_FMIN: {"jax": "fmin", "torch": "fmin"},
    ca.OP_FMAX: {"jax": "fmax", "torch": "fmax"}, ca.OP_COPYSIGN: {"jax": "copysign", "torch": "copysign"},
    ca.OP_HYPOT: {"jax": "hypot", "torch": "hypot"}, ca.OP_FMOD: {"jax": "fmod", "torch": "fmod"},
    ca.OP_REMAINDER: {"jax": "remainder", "torch": "remainder"},
}
BINARY = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_POW, ca.OP_CONSTPOW, ca.OP_LT, ca.OP_LE, ca.OP_EQ,
          ca.OP_NE, ca.OP_AND, ca.OP_OR, ca.OP_IF_ELSE_ZERO} | set(_BINARY_NAMED)
#: the module alias of each backend in the generated code, and how a boolean array becomes the dtype
BACKENDS = {"jax": dict(mod="jnp", cast="astype(dtype)"), "torch": dict(mod="torch", cast="to(dtype)")}
_OP_NAMES = {getattr(ca, k): k[3:].lower() for k in dir(ca) if k.startswith("OP_")}

#: double-precision folding of an operation on constants (CasADi's semantics)
_FOLD = {
    ca.OP_ASSIGN: lambda a: a, ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b, ca.OP_DIV: lambda a, b: _div(a, b), ca.OP_NEG: lambda a: -a,
    ca.OP_TWICE: lambda a: a + a, ca.OP_SQ: lambda a: a * a, ca.OP_INV: lambda a: _div(1.0, a),
    ca.OP_SQRT: math.sqrt, ca.OP_SIN: math.sin, ca.OP_COS: math.cos, ca.OP_TAN: math.tan, ca.OP_EXP: math.exp,
    ca.OP_LOG: math.log, ca.OP_FABS: abs, ca.OP_SIGN: lambda a: float((a > 0) - (a < 0)),
    ca.OP_ATAN2: math.atan2, ca.OP_POW: lambda a, b: a ** b, ca.OP_CONSTPOW: lambda a, b: a ** b,
    ca.OP_FMIN: min, ca.OP_FMAX: max, ca.OP_LT: lambda a, b: float(a < b), ca.OP_LE: lambda a, b: float(a <= b),
    ca.OP_EQ: lambda a, b: float(a == b), ca.OP_NE: lambda a, b: float(a != b),
    ca.OP_IF_ELSE_ZERO: lambda c, x: x if c != 0 else 0.0,
}


def _div(a, b):
    if b == 0:
        return math.copysign(math.inf, a) * math.copysign(1.0, b) if a != 0 else math.nan
    return a / b


class Unsupported(Exception):
    """An instruction the array code generator cannot write (e.g. a call node)."""


@dataclass
class ArrayCode:
    """The body of one generated function: ``lines`` (Python statements, no indentation) that read the
    input arrays ``in_names`` (each already of shape ``batch + (size,)``) and leave, for each output,
    the expressions of its entries (row-major) in ``outputs``."""
    lines: list = field(default_factory=list)
    outputs: list = field(default_factory=list)     # per output: list of entry expressions
    n_ops: int = 0


def literal(x: float) -> str:
    """A Python float literal that reads back as exactly ``x`` (``_INF``/``_NAN`` for the others)."""
    x = float(x)
    if math.isnan(x):
        return "_NAN"
    if math.isinf(x):
        return "_INF" if x > 0 else "(-_INF)"
    text = repr(x)
    return f"({text})" if text.startswith("-") else text


@dataclass
class Program:
    """The SX algorithm of a function as read from CasADi once (:func:`instructions`): ``ops``
    ``[(op, inputs, outputs, constant)]`` (``constant``: the value of an ``OP_CONST``, else None) and
    ``out_sizes``, the number of entries of each (dense) output."""
    ops: list
    out_sizes: list


def instructions(f: ca.Function) -> Program:
    """The :class:`Program` of the SX function ``f``. :func:`translate` for several backends reuses it:
    each CasADi query is one Python call, and the Panda's 17 learning functions have ~50,000
    instructions."""
    if not f.is_a("SXFunction"):
        raise Unsupported(f"{f.class_name()} (only SX functions are translated)")
    ops = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ops.append((op, f.instruction_input(k), f.instruction_output(k),
                    float(f.instruction_constant(k)) if op == ca.OP_CONST else None))
    return Program(ops, [f.nnz_out(o) for o in range(f.n_out())])


def translate(f, backend: str, in_names) -> ArrayCode:
    """The array code of the SX function ``f`` (dense inputs and outputs; or its :func:`instructions`) for
    ``backend`` (``jax``/``torch``).

    ``in_names``: the Python names of the input arrays. The generated lines may use ``z`` (zeros of the
    batch shape, dtype and device of the inputs), ``dtype`` and ``_columns`` (an input's entries along its last
    axis); constant output entries are ``z + c``.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown array backend {backend!r}")
    program = f if isinstance(f, Program) else instructions(f)
    mod, cast = BACKENDS[backend]["mod"], BACKENDS[backend]["cast"]
    code = ArrayCode(outputs=[[None] * size for size in program.out_sizes])
    const = {}                      # slot -> its value, while the slot holds a constant
    divisors = _divisor_uses(program)
    version = {}                    # slot -> how many times it was written
    reciprocal = {}                 # (slot, version) -> the name of 1 / that value
    columns = {}                    # input -> the name of the tuple of its entries (arrays of the batch shape)
    for k, (op, ins, outs, constant) in enumerate(program.ops):
        if op == ca.OP_DIV and ins[1] not in const and divisors.get((ins[1], version.get(ins[1], 0)), 0) > 1:
            key = (ins[1], version.get(ins[1], 0))
            if key not in reciprocal:
                reciprocal[key] = f"r{key[0]}_{key[1]}"
                code.lines.append(f"{reciprocal[key]} = {_reciprocal(f'w{ins[1]}', backend)}")
                code.n_ops += 1
            a = literal(const[ins[0]]) if ins[0] in const else f"w{ins[0]}"
            code.lines.append(f"w{outs[0]} = {a} * {reciprocal[key]}")
            code.n_ops += 1
            const.pop(outs[0], None)
            version[outs[0]] = version.get(outs[0], 0) + 1
            continue
        if op != ca.OP_OUTPUT:
            version[outs[0]] = version.get(outs[0], 0) + 1
        if op == ca.OP_OUTPUT:
            slot = ins[0]
            o, nz = outs
            if slot in const:
                code.outputs[o][nz] = f"(z + {literal(const[slot])})"
            else:         # the slot may be reused later: bind the value to a name of its own (no copy)
                code.lines.append(f"y{o}_{nz} = w{slot}")
                code.outputs[o][nz] = f"y{o}_{nz}"
            continue
        slot = outs[0]
        if op == ca.OP_INPUT:
            arg, nz = ins
            if arg not in columns:           # the input's entries, split once (one library call, not one per entry)
                columns[arg] = f"{in_names[arg]}_c"
                code.lines.append(f"{columns[arg]} = _columns({in_names[arg]})")
            code.lines.append(f"w{slot} = {columns[arg]}[{nz}]")
            const.pop(slot, None)
            continue
        if op == ca.OP_CONST:
            const[slot] = constant
            continue
        operands = list(ins[:2] if op in BINARY else ins[:1])
        if all(s in const for s in operands) and op in _FOLD:
            try:
                const[slot] = float(_FOLD[op](*[const[s] for s in operands]))
            except (ValueError, OverflowError, ZeroDivisionError):
                const[slot] = math.nan
            continue
        a = [literal(const[s]) if s in const else f"w{s}" for s in operands]
        expr = _expression(op, a, operands, const, backend, mod, cast)
        code.lines.append(f"w{slot} = {expr}")
        code.n_ops += 1
        const.pop(slot, None)
    for o, entries in enumerate(code.outputs):
        for nz, e in enumerate(entries):
            if e is None:                   # not written: a structural zero (outputs are densified first)
                entries[nz] = "(z + 0.0)"
    return code


def _divisor_uses(program: Program) -> dict:
    """``{(slot, version): n}``: how many divisions divide by the ``version``-th value written into ``slot``.

    A value that divides several times becomes one reciprocal and multiplications in the array code:
    XLA:CPU does not duplicate a division into the fusions that use it, so each division is a fusion
    boundary whose inputs every consumer fusion recomputes (the Panda's ``qdd``: 28 divisions by 7
    pivots; one reciprocal per pivot halves its fused instructions, its compile time and its run
    time). The results differ from the C's divisions by rounding only."""
    uses, version = {}, {}
    for op, ins, outs, _ in program.ops:
        if op == ca.OP_DIV:
            key = (ins[1], version.get(ins[1], 0))
            uses[key] = uses.get(key, 0) + 1
        if op != ca.OP_OUTPUT:
            version[outs[0]] = version.get(outs[0], 0) + 1
    return uses


def _reciprocal(x: str, backend: str) -> str:
    """``1 / x`` in the array code. JAX: the module's ``_recip`` (Newton's method under tracing: XLA:CPU
    ends a fusion at every division but fuses multiplications into the function); PyTorch: the division."""
    return f"_recip({x})" if backend == "jax" else f"1.0 / {x}"


def _expression(op, a, operands, const, backend, mod, cast):
    if backend == "jax" and op == ca.OP_DIV and operands[1] not in const:
        return f"{a[0]} * {_reciprocal(a[1], backend)}"
    if backend == "jax" and op == ca.OP_INV:
        return _reciprocal(a[0], backend)
    if op in _COMMON:
        return _COMMON[op].format(a=a[0], b=a[1] if len(a) > 1 else "", cast=cast)
    if op in _UNARY:
        return f"{mod}.{_UNARY[op]}({a[0]})"
    if op in _UNARY_NAMED:
        fn = _UNARY_NAMED[op][backend]
        return f"{fn if fn.startswith('_') else mod + '.' + fn}({a[0]})"
    # functions of two arrays: torch wants tensors for both, so a constant operand becomes z + c
    b = [f"(z + {x})" if (backend == "torch" and s in const) else x for x, s in zip(a, operands)]
    if op in _BINARY_NAMED:
        return f"{mod}.{_BINARY_NAMED[op][backend]}({b[0]}, {b[1]})"
    if op == ca.OP_IF_ELSE_ZERO:
        return f"{mod}.where({a[0]} != 0, {b[1]}, z)"
    raise Unsupported(_OP_NAMES.get(op, str(op)))
