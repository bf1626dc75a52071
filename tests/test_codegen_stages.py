"""The JAX target's materialisation point (symkin.codegen.stages.split, the module's _stage/_materialised).

``split`` reorders an SX algorithm so that the operations that do not depend on a division come first.
Checked against CasADi's own evaluation of the function (its virtual machine, one double operation per
instruction): the reordered program, run by a plain interpreter of its operations on Python floats,
gives the same values bit for bit as the original program and as CasADi; no operation before the point
depends on a division; the values handed over at the point are exactly those read after it; and the
slots it allocates never hold two live values (the interpreter would read an overwritten value). The
module's ``_materialised`` is tested in test_codegen_jax.py.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symkin.codegen import catalog
from symkin.codegen.array_code import _FOLD, BINARY, instructions
from symkin.codegen.stages import split

SEED = 2028


def _run(program, args):
    """The outputs of ``program`` at ``args`` (lists of floats), one Python float operation per instruction."""
    w, out = {}, [[0.0] * n for n in program.out_sizes]
    for op, ins, outs, constant in program.ops:
        if op == ca.OP_INPUT:
            w[outs[0]] = args[ins[0]][ins[1]]
        elif op == ca.OP_CONST:
            w[outs[0]] = constant
        elif op == ca.OP_OUTPUT:
            out[outs[0]][outs[1]] = w[ins[0]]
        else:
            w[outs[0]] = _FOLD[op](*[w[s] for s in (ins[:2] if op in BINARY else ins[:1])])
    return out


def _writes(program):
    """Per operation: the slots it reads and the slot it writes (None for outputs)."""
    for op, ins, outs, _ in program.ops:
        reads = [] if op in (ca.OP_INPUT, ca.OP_CONST) else list(ins[:2] if op in BINARY else ins[:1])
        yield op, reads, None if op == ca.OP_OUTPUT else outs[0]


@pytest.mark.parametrize("robot_name, quantity", [("ur5", "qdd"), ("planar2r", "qdd"), ("ur5", "M")])
def test_split_keeps_every_value_and_puts_the_divisions_last(robot_name, quantity):
    import symkin
    e = catalog._one(symkin.load(robot_name), quantity, quantity)
    f = e.c_function(e.key)
    program = instructions(f)
    staged = split(program)
    rng = np.random.default_rng(SEED)
    for _ in range(3):
        args = [list(rng.uniform(-1.5, 1.5, f.nnz_in(i))) for i in range(f.n_in())]
        ref = [list(np.asarray(y, dtype=float).ravel(order="F")) for y in f.call([np.array(a) for a in args])]
        a, b = _run(program, args), _run(staged, args)
        assert a == b == ref                    # the same operations on the same operands, in CasADi's doubles
    if quantity == "M":                         # no division: nothing to split
        assert staged is program and staged.stage is None
        return
    at, crossing = staged.stage
    # one pass over the reordered program: per slot, the operation that wrote it, and whether its value is a
    # constant or depends on a division by a value that is not a constant
    writer, const, late, handed = {}, {}, set(), set()
    for k, (op, reads, write) in enumerate(_writes(staged)):
        if k >= at:                             # read after the point, written before it: handed over
            handed |= {s for s in reads if writer[s] < at and staged.ops[writer[s]][0] != ca.OP_INPUT
                       and not const[writer[s]]}
        if write is None:
            continue
        divisor = reads[1] if op == ca.OP_DIV else reads[0] if op == ca.OP_INV else None
        const[k] = op == ca.OP_CONST or (op != ca.OP_INPUT and all(const[writer[s]] for s in reads))
        if (divisor is not None and not const[writer[divisor]]) or any(writer[s] in late for s in reads):
            late.add(k)
        writer[write] = k
    assert late and min(late) == at             # the point is just before the first such operation
    assert set(crossing) == handed
