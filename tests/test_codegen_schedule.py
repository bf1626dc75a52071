"""The batch kernels' instruction order (symkin.codegen.schedule): the same instructions, each after its
operands, computing the same values.

Independent reference: CasADi's own evaluation of the function (a seeded random DAG of +, -, *, /,
negation and squares over 6 inputs, with shared subexpressions and constant outputs); the reordered
SSA algorithm is run by a small interpreter (Python floats are IEEE doubles), which must agree bit
for bit: reordering changes no operation and no operand.
"""
from __future__ import annotations

import math
import operator

import casadi as ca
import numpy as np

from symkin.codegen import schedule

SEED = 27

_BINARY = {ca.OP_ADD: operator.add, ca.OP_SUB: operator.sub, ca.OP_MUL: operator.mul, ca.OP_DIV: operator.truediv}
_UNARY = {ca.OP_NEG: operator.neg, ca.OP_SQ: lambda a: a * a, ca.OP_TWICE: lambda a: 2 * a}


def _random_function(rng, n_nodes=400, n_out=40):
    x = ca.SX.sym("x", 6)
    values = [x[i] for i in range(6)] + [ca.SX(c) for c in (0.5, -2.0, 3.25)]
    for _ in range(n_nodes):
        a = values[int(len(values) - 1 - min(rng.geometric(0.08), len(values) - 1))]   # mostly recent ones
        b = values[int(rng.integers(len(values)))]
        kind = rng.integers(6)
        values.append([a + b, a - b, a * b, a / (1 + b * b), -a, a * a][kind])
    picks = [values[int(i)] for i in rng.integers(9, len(values), n_out)]
    outs = ca.vertcat(*picks[: n_out // 2], ca.SX(0.0), ca.SX(0.0), ca.SX(1.5), *picks[n_out // 2:])
    return ca.Function("f", [x], [outs, ca.vertcat(ca.SX(0.0), x[0] * x[1])])


def _run(alg, args, n_out_sizes):
    """Evaluate a schedule.Algorithm on one state (list of input vectors)."""
    slot, outs = {}, [[None] * m for m in n_out_sizes]
    for k in range(alg.n_instructions()):
        op, ins, res = alg.instruction_id(k), alg.instruction_input(k), alg.instruction_output(k)
        if op == ca.OP_INPUT:
            slot[res[0]] = float(args[ins[0]][ins[1]])
        elif op == ca.OP_CONST:
            slot[res[0]] = float(alg.instruction_constant(k))
        elif op == ca.OP_OUTPUT:
            outs[res[0]][res[1]] = slot[ins[0]]
        elif op in _BINARY:
            slot[res[0]] = _BINARY[op](slot[ins[0]], slot[ins[1]])
        elif op in _UNARY:
            slot[res[0]] = _UNARY[op](slot[ins[0]])
        else:
            raise AssertionError(f"operation {op} not in the interpreter")
    return outs


def test_the_schedule_is_a_topological_order_of_the_same_instructions():
    rng = np.random.default_rng(SEED)
    f = _random_function(rng)
    nodes = schedule._nodes(f)
    order = schedule.schedule(nodes)
    assert sorted(order) == list(range(f.n_instructions()))
    at = {k: t for t, k in enumerate(order)}
    for k, (_, args, _) in enumerate(nodes):
        assert all(at[a] < at[k] for a in args)


def test_the_scheduled_algorithm_computes_the_same_values_bit_for_bit():
    rng = np.random.default_rng(SEED + 1)
    f = _random_function(rng)
    alg = schedule.algorithm(f)
    assert alg.n_instructions() == f.n_instructions()
    sizes = [f.nnz_out(o) for o in range(f.n_out())]
    for _ in range(5):
        x = rng.uniform(-2, 2, 6)
        got = _run(alg, [x], sizes)
        want = [np.asarray(v).ravel() for v in f(x)] if f.n_out() > 1 else [np.asarray(f(x)).ravel()]
        for g, w in zip(got, want):
            assert all((a == b) or (math.isnan(a) and math.isnan(b)) for a, b in zip(g, w)), (g, w)
