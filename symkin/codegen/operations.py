"""Operation counts of a CasADi SX function, read from its instruction list (the graph the C code is
generated from, after common-subexpression elimination): multiplications, divisions, additions,
transcendental calls, and the other operations.

``symkin export`` prints them for every exported function, the generated header documents them,
and ``bench/bench_codegen.py`` tables them next to the instruction counts and timings.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

#: op -> its infix expression, the same in C (scalars or vector lanes), NumPy, JAX and PyTorch
#: (``{a}``, ``{b}``: the operands); the code writers add what their languages spell differently
INFIX = {
    ca.OP_ASSIGN: "{a}",
    ca.OP_ADD: "{a} + {b}",
    ca.OP_SUB: "{a} - {b}",
    ca.OP_MUL: "{a} * {b}",
    ca.OP_DIV: "{a} / {b}",
    ca.OP_NEG: "-{a}",
    ca.OP_TWICE: "{a} + {a}",
    ca.OP_SQ: "{a} * {a}",
}
_MUL = {ca.OP_MUL, ca.OP_SQ}                                 # x * y, x^2
_DIV = {ca.OP_DIV, ca.OP_INV}                                # x / y, 1 / x
_ADD = {ca.OP_ADD, ca.OP_SUB, ca.OP_TWICE}                   # x + y, x - y, 2 x
_TRANSCENDENTAL = {getattr(ca, f"OP_{k}"): k.lower() for k in (
    "SIN", "COS", "TAN", "ASIN", "ACOS", "ATAN", "ATAN2", "EXP", "LOG", "SQRT", "POW", "CONSTPOW",
    "SINH", "COSH", "TANH", "ASINH", "ACOSH", "ATANH", "ERF", "ERFINV", "LOG1P", "EXPM1", "HYPOT")
    if hasattr(ca, f"OP_{k}")}
_NOT_OPERATIONS = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}


@dataclass(frozen=True)
class OperationCounts:
    instructions: int          # every instruction of the SX function (inputs, outputs, constants included)
    multiplications: int       # products and squares
    divisions: int             # quotients and reciprocals
    additions: int             # sums, differences (and doublings)
    transcendental: int        # sin, cos, sqrt, atan2, ... (calls to libm)
    other: int                 # negations, sign, fabs, comparisons, selections
    by_function: dict = field(default_factory=dict)   # transcendental calls by name, e.g. {"sin": 7, "cos": 7}

    @property
    def operations(self) -> int:
        return self.multiplications + self.divisions + self.additions + self.transcendental + self.other

    def text(self) -> str:
        """``812 mul, 14 div, 690 add, 14 transcendental (cos 7, sin 7), 21 other; 1790 SX instructions``."""
        calls = ", ".join(f"{k} {v}" for k, v in sorted(self.by_function.items()))
        return (f"{self.multiplications} mul, {self.divisions} div, {self.additions} add, "
                f"{self.transcendental} transcendental{f' ({calls})' if calls else ''}, {self.other} other; "
                f"{self.instructions} SX instructions")

    def as_dict(self) -> dict:
        return {"instructions": self.instructions, "multiplications": self.multiplications,
                "divisions": self.divisions, "additions": self.additions, "transcendental": self.transcendental,
                "other": self.other, "transcendental_by_function": dict(sorted(self.by_function.items()))}


def count_operations(f: ca.Function) -> OperationCounts:
    """The operation counts of an SX ``Function`` (see :class:`OperationCounts`)."""
    if not f.is_a("SXFunction"):
        raise ValueError(f"{f.name()}: operation counts need an SX function")
    mul = div = add = other = 0
    calls = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op in _NOT_OPERATIONS:
            continue
        if op in _MUL:
            mul += 1
        elif op in _DIV:
            div += 1
        elif op in _ADD:
            add += 1
        elif op in _TRANSCENDENTAL:
            name = _TRANSCENDENTAL[op]
            calls[name] = calls.get(name, 0) + 1
        else:
            other += 1
    return OperationCounts(int(f.n_instructions()), mul, div, add, sum(calls.values()), other, calls)
