"""A materialisation point for the JAX target: the division-free part of an SX algorithm first, then the rest.

XLA:CPU without multi-output fusion (JAX 0.6, or JAX 0.10 without the module's ``XLA_FLAGS_CPU``)
makes each division a fusion of its own: an expensive operation with several users is never duplicated,
so it is written to memory, and every fusion that reads it recomputes, from the inputs, every cheap
value it needs besides. The Panda's ``qdd`` (the mass matrix and the bias, then an LDL solve whose 7
pivots divide) compiles to 45 fusions of 14,275 instructions, 209 sines and 209 cosines where the
algorithm has 6 of each: the kinematics and the mass matrix are computed again in every fusion after a
pivot (bench/README.md).

:func:`split` reorders the algorithm so that every operation that does not depend on a division comes
first (the kinematics, ``M``, the bias: the expensive part), then those that do (the solve), and marks
the point between them with the values the second part reads. The generated module hands them to
``_stage``, which, without multi-output fusion, writes them to memory in one loop (divided by 1, an
operation XLA does not duplicate: the values are unchanged), so that XLA cannot recompute the first part
in the fusions of the second. Every operation keeps its operands, so the values are the same as in
CasADi's order, bit for bit.
"""
from __future__ import annotations

import casadi as ca

from .array_code import _FOLD, BINARY, Program


def split(program: Program) -> Program:
    """``program`` with its division-free operations first and ``stage`` set (see the module docstring),
    its work-vector slots allocated again; ``program`` itself when one of the two parts is empty."""
    nodes, writer = [], {}
    for op, ins, outs, constant in program.ops:
        if op in (ca.OP_INPUT, ca.OP_CONST):
            args = ()
        else:
            args = tuple(writer[s] for s in (ins[:2] if op in BINARY else ins[:1]))
        nodes.append((op, args, ins, outs, constant))
        if op != ca.OP_OUTPUT:
            writer[outs[0]] = len(nodes) - 1
    const = [False] * len(nodes)
    late = [False] * len(nodes)       # depends on a division by a value that is not a constant
    for k, (op, args, _, _, _) in enumerate(nodes):
        if op == ca.OP_OUTPUT:
            continue
        const[k] = op == ca.OP_CONST or (op in _FOLD and op != ca.OP_INPUT and args and all(const[a] for a in args))
        divides = (op == ca.OP_DIV and not const[args[1]]) or (op == ca.OP_INV and not const[args[0]])
        late[k] = divides or any(late[a] for a in args)
    body = [k for k, n in enumerate(nodes) if n[0] not in (ca.OP_OUTPUT, ca.OP_INPUT, ca.OP_CONST)]
    first = [k for k in body if not late[k]]
    second = [k for k in body if late[k]]
    if not first or not second:
        return program
    outputs = [k for k, n in enumerate(nodes) if n[0] == ca.OP_OUTPUT]
    order = []
    placed = [False] * len(nodes)
    for k in first + second + outputs:
        for a in nodes[k][1]:             # an input entry or a constant just before its first use
            if nodes[a][0] in (ca.OP_INPUT, ca.OP_CONST) and not placed[a]:
                placed[a] = True
                order.append(a)
        placed[k] = True
        order.append(k)
    at = order.index(second[0])
    before = set(order[:at])
    crossing = sorted({a for k in order[at:] for a in nodes[k][1]
                       if a in before and nodes[a][0] not in (ca.OP_INPUT, ca.OP_CONST) and not const[a]})
    # slots again, by last use (the values of one part reuse slots as CasADi's did)
    last = {}
    for i, k in enumerate(order):
        for a in nodes[k][1]:
            last[a] = i
    for a in crossing:                    # read by _stage at the boundary
        last[a] = max(last[a], at)
    slot, free, used, ops = {}, [], 0, []
    for i, k in enumerate(order):
        op, args, ins, outs, constant = nodes[k]
        new_ins = tuple(slot[a] for a in args)
        for a in dict.fromkeys(args):
            if last[a] == i:
                free.append(slot[a])
        if op == ca.OP_OUTPUT:
            ops.append((op, new_ins, outs, constant))
            continue
        if free:
            s = free.pop()
        else:
            s, used = used, used + 1
        slot[k] = s
        if op == ca.OP_INPUT:
            new_ins = ins
        elif op not in (ca.OP_CONST,):
            new_ins = new_ins + tuple(ins[len(new_ins):])
        ops.append((op, new_ins, (s,) + tuple(outs[1:]), constant))
        if k not in last:                 # never read (CasADi does not write such values; keep it safe)
            free.append(s)
    return Program(ops, program.out_sizes, stage=(at, [slot[a] for a in crossing]))
