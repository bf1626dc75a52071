"""The order in which a vector kernel evaluates a CasADi SX algorithm: shorter live ranges, fewer spills.

CasADi's algorithm of a function (``f.instruction_id(k)``, ...) is a depth-first order from the
outputs, written for one state at a time, its values in a work vector of reused slots. A batch kernel
(:mod:`.batch`) holds every value as a vector of ``W`` lanes in one of the CPU's 16 vector registers;
a derivative function keeps hundreds of values alive at once, so the compiler spills most of them to
the stack, and on AVX2 (two 256-bit loads per cycle, against three scalar ones) the kernel is bound by
the reloads. :func:`algorithm` rewrites the algorithm in SSA form (one name per value) and
:func:`schedule` reorders it by greedy list scheduling on its DAG (Sethi-Ullman's goal, register
pressure, for a DAG): of the instructions whose operands are ready it takes the one that ends the most
live ranges (the last use of its operands, counted up to 2) less the one it starts, then the one whose
operands were computed last (they are still in registers), then CasADi's order. Inputs and constants are not
registers (a load or an operand from memory): each is placed just before its first use.

Every instruction keeps its operands and its operation, so the values are the same as in CasADi's
order bit for bit (the compiler's contraction into fused multiply-adds may pair different operations:
differences of one rounding, as between any two compilers). For the Panda's ``rnea_derivatives``
kernel this cuts GCC's loads from the stack by about 15 % (bench/README.md). The regressors keep CasADi's
order (:data:`.batch.CASADI_ORDER`: their kernels are faster so).
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass

import casadi as ca

from .array_code import instructions

#: operations that are not values in registers: an input entry (a load) and a constant
LEAVES = (ca.OP_INPUT, ca.OP_CONST)


@dataclass
class Algorithm:
    """An SX algorithm with CasADi's accessors (``instruction_id(k)``, ...), its slots renamed so that
    every value has one slot of its own (instruction ``k`` of the original writes slot ``k``)."""
    ops: list
    inputs: list      # per instruction: operand slots; (argument, entry) for an input
    outputs: list     # per instruction: (slot,); (output, entry) for an output
    constants: list

    def n_instructions(self):
        return len(self.ops)

    def instruction_id(self, k):
        return self.ops[k]

    def instruction_input(self, k):
        return self.inputs[k]

    def instruction_output(self, k):
        return self.outputs[k]

    def instruction_constant(self, k):
        return self.constants[k]


def algorithm(f: ca.Function, order=None) -> Algorithm:
    """``f``'s algorithm in SSA form, in ``order`` (indices of its instructions; default: :func:`schedule`)."""
    nodes = _nodes(f)
    order = schedule(nodes) if order is None else order
    alg = Algorithm([], [], [], [])
    for k in order:
        op, args, extra = nodes[k]
        alg.ops.append(op)
        alg.inputs.append(extra if op == ca.OP_INPUT else args)
        alg.outputs.append(extra if op == ca.OP_OUTPUT else (k,))
        alg.constants.append(extra if op == ca.OP_CONST else 0.0)
    return alg


def _nodes(f):
    """Per instruction ``(op, operand instructions, extra)``: extra is (argument, entry) of an input,
    (output, entry) of an output, the value of a constant (from the algorithm as
    :func:`.array_code.instructions` reads it)."""
    writer, nodes = {}, []
    for k, (op, ins, outs, constant) in enumerate(instructions(f).ops):
        if op == ca.OP_INPUT:
            nodes.append((op, (), tuple(ins)))
        elif op == ca.OP_CONST:
            nodes.append((op, (), constant))
        elif op == ca.OP_OUTPUT:
            nodes.append((op, (writer[ins[0]],), tuple(outs)))
            continue
        else:
            nodes.append((op, tuple(writer[s] for s in ins), None))
        writer[outs[0]] = k
    return nodes


def schedule(nodes) -> list:
    """The instructions of ``nodes`` (:func:`_nodes`) in list-scheduling order (see the module docstring)."""
    n = len(nodes)
    leaf = [op in LEAVES for op, _, _ in nodes]
    users = [[] for _ in range(n)]
    for k, (_, args, _) in enumerate(nodes):
        for a in set(args):
            users[a].append(k)
    remaining = [len(u) for u in users]            # users of a value not yet scheduled
    missing = [sum(1 for a in set(args) if not leaf[a]) for _, args, _ in nodes]
    pos = [-1] * n                                 # when a value was computed
    kills = [0] * n
    ready, order, placed = [], [], [False] * n

    def push(k):
        gain = min(kills[k], 2) - (nodes[k][0] != ca.OP_OUTPUT)
        heapq.heappush(ready, (-gain, -_recent(k), k, kills[k]))

    def _recent(k):
        return max((pos[a] for a in nodes[k][1] if not leaf[a]), default=-1)

    for k in range(n):
        if not leaf[k] and missing[k] == 0:
            kills[k] = sum(1 for a in set(nodes[k][1]) if not leaf[a] and remaining[a] == 1)
            push(k)
    while ready:
        _, _, k, stamp = heapq.heappop(ready)
        if placed[k] or stamp != kills[k]:
            continue                               # an outdated entry
        for a in dict.fromkeys(nodes[k][1]):
            if leaf[a] and not placed[a]:          # an input or constant: just before its first use
                placed[a] = True
                order.append(a)
            remaining[a] -= 1
            if not leaf[a] and remaining[a] == 1:  # its last user now ends its live range
                last = next(u for u in users[a] if not placed[u] and u != k)
                if missing[last] == 0:
                    kills[last] += 1
                    push(last)
        placed[k] = True
        pos[k] = len(order)
        order.append(k)
        for u in users[k]:
            missing[u] -= 1
            if missing[u] == 0:
                kills[u] = sum(1 for a in set(nodes[u][1]) if not leaf[a] and remaining[a] == 1)
                push(u)
    order += [k for k in range(n) if not placed[k]]   # leaves no instruction uses
    return order
