"""Vectorised, multi-threaded batch kernels: ``NAME_batch.c`` and ``NAME_kernels.inc``.

For every exported function the scalar C (CasADi's code generator, in ``NAME.c``) evaluates one
state. The batch entry points evaluate ``W`` states per instruction stream instead: this module
walks the CasADi SX algorithm of the function (``f.n_instructions()``, ``f.instruction_id(k)``,
``instruction_input/output/constant``) in SSA form, reordered for register pressure
(:mod:`.schedule`: one C variable per value), and writes every instruction as one operation on
``W``-wide vectors (GCC/Clang vector extensions). A kernel reads ``W`` rows (states) of each
row-major input, transposes them into structure-of-arrays vectors (``sk_get``: whole-row vector
loads and ``W x W`` shuffle transposes), runs the instructions, and transposes every output back
straight into the caller's rows, a tile of ``W`` entries as soon as the kernel has computed it
(``sk_tile``, which also finds the lanes whose output is not finite: the return codes of ``NAME.h``).
Constant output entries are not computed per state: a tile of ``W`` of them is written as one vector
into every row (``sk_ctile``, :func:`_outputs`).
``templates/c_batch_kernels.inc.j2`` holds the vector helpers and the kernels;
``NAME_batch.c`` (``templates/c_batch.c.j2``) includes it once per instruction set (AVX-512: W = 8,
AVX2 + FMA: W = 4, else W = 2), picks the widest the CPU runs, pads the last block, writes large
results with non-temporal stores, and splits the batch over threads.

Operations map one to one onto vector operations (``+ - * /``, comparisons as masks, ``if_else``
as a select, ``fabs``/``fmin``/``fmax``/``sign``/``copysign`` as bit operations and selects,
``sqrt`` as the correctly rounded vector square root); ``sin`` and ``cos`` use a vectorised
Cody-Waite reduction and fdlibm's polynomials (<= 1 ulp; a state with an argument beyond
2^20 pi/2 is evaluated again by the scalar function), those of an input entry all at once
before the rest; the other transcendental functions (``exp``, ``atan2``, ``pow``, ...) call libm
lane by lane. A function with an instruction outside that list (e.g. a call node) keeps the
scalar loop: its batch entry points still split over threads, and :func:`kernel` says why.
An export with ``--precision single`` has no kernels (see :func:`render_batch`). The kernel of a large
function (over :data:`symkin.codegen.c.LARGE_FUNCTION` instructions) is written but compiled only with
``-DSYMKIN_BATCH_LARGE``: without it, that function's batch is the scalar loop (docs/codegen.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

from . import c as c_target
from . import schedule
from .operations import INFIX
from .render import render

#: op -> C expression on vectors (a: first operand, b: second)
_VECTOR = {
    **INFIX,
    ca.OP_INV: "sk_one() / {a}",
    ca.OP_SQRT: "sk_sqrt({a})",
    ca.OP_FABS: "sk_fabs({a})",
    ca.OP_SIGN: "sk_sign({a})",
    ca.OP_COPYSIGN: "sk_copysign({a}, {b})",
    ca.OP_FMIN: "sk_fmin({a}, {b})",
    ca.OP_FMAX: "sk_fmax({a}, {b})",
    ca.OP_LT: "sk_true({a} < {b})",
    ca.OP_LE: "sk_true({a} <= {b})",
    ca.OP_EQ: "sk_true({a} == {b})",
    ca.OP_NE: "sk_true({a} != {b})",
    ca.OP_NOT: "sk_true({a} == sk_zero())",
    ca.OP_AND: "sk_true(sk_nonzero({a}) & sk_nonzero({b}))",
    ca.OP_OR: "sk_true(sk_nonzero({a}) | sk_nonzero({b}))",
    ca.OP_IF_ELSE_ZERO: "sk_and({b}, sk_nonzero({a}))",
}
#: op -> the libm function applied lane by lane (the scalar code calls the same one)
_LANEWISE_1 = {ca.OP_EXP: "exp", ca.OP_LOG: "log", ca.OP_TAN: "tan", ca.OP_ASIN: "asin", ca.OP_ACOS: "acos",
               ca.OP_ATAN: "atan", ca.OP_FLOOR: "floor", ca.OP_CEIL: "ceil", ca.OP_ERF: "erf",
               ca.OP_SINH: "sinh", ca.OP_COSH: "cosh", ca.OP_TANH: "tanh", ca.OP_ASINH: "asinh",
               ca.OP_ACOSH: "acosh", ca.OP_ATANH: "atanh", ca.OP_LOG1P: "log1p", ca.OP_EXPM1: "expm1"}
_LANEWISE_2 = {ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow", ca.OP_FMOD: "fmod", ca.OP_ATAN2: "atan2",
               ca.OP_HYPOT: "hypot", ca.OP_REMAINDER: "remainder"}
_TRIG = {ca.OP_SIN: "s", ca.OP_COS: "c"}
_OP_NAMES = {getattr(ca, k): k[3:].lower() for k in dir(ca) if k.startswith("OP_")}


#: the exported functions whose kernels keep CasADi's order (depth first from the outputs) instead of
#: :func:`.schedule.schedule`'s: the regressors, measured faster so (``regressor`` 12 % on the Panda, 5 % on
#: the UR5; ``base_regressor`` 9 % on the Panda), where every other function measured (``tau``, ``M``,
#: ``qdd``, the derivatives, ``fk``, the Jacobians) runs faster list-scheduled (bench/README.md, "where the
#: derivative kernels' time goes")
CASADI_ORDER = frozenset({"regressor", "base_regressor"})


class Unsupported(Exception):
    """An instruction the kernel generator does not vectorise (the function keeps the scalar loop)."""


@dataclass
class Kernel:
    """The vector kernel of one exported function (``body`` empty when it is not vectorised)."""
    key: str
    n_x: int                      # doubles of all inputs of one state
    n_y: int                      # doubles of all (row-major) outputs of one state
    body: list = field(default_factory=list)   # C lines, indented
    reason: str = ""              # why there is no kernel
    n_ops: int = 0                # vector operations (instructions minus inputs, outputs and constants)
    instructions: int = 0         # SX instructions of the function (above c.LARGE_FUNCTION: a large one)

    @property
    def simd(self) -> bool:
        return bool(self.body)


def kernel(function: ca.Function, key: str, batched=None) -> Kernel:
    """The vector kernel of ``function`` (dense outputs, row-major: :meth:`Exported.c_function`;
    one or several, e.g. ``rnea_derivatives``).

    ``batched[i]``: input ``i`` has one row per state (default); False for ``p``, one vector for all.
    """
    sizes = [function.nnz_in(i) for i in range(function.n_in())]
    batched = [True] * len(sizes) if batched is None else list(batched)
    out_sizes = [function.nnz_out(o) for o in range(function.n_out())]
    k = Kernel(key, sum(sizes), sum(out_sizes))
    if not function.is_a("SXFunction"):
        k.reason = f"{function.class_name()} (only SX functions are vectorised)"
        return k
    if any(function.nnz_out(o) != function.numel_out(o) for o in range(function.n_out())):
        k.reason = "an output is not dense"
        return k
    k.instructions = int(function.n_instructions())
    try:
        order = range(k.instructions) if key in CASADI_ORDER else None
        k.body, k.n_ops = _body(schedule.algorithm(function, order), sizes, batched, out_sizes)
    except Unsupported as exc:
        k.reason = f"instruction {exc} is not vectorised"
    return k


def _body(f: ca.Function, sizes, batched, out_sizes):
    n = f.n_instructions()
    ops = [f.instruction_id(i) for i in range(n)]
    ins = [f.instruction_input(i) for i in range(n)]
    outs = [f.instruction_output(i) for i in range(n)]
    # outputs: entry k of output o is entry y_off[o] + k of all the outputs of one state (every one
    # must be written); out[o] points to the SK_W rows of output o
    y_off = [sum(out_sizes[:o]) for o in range(len(out_sizes))]
    n_y = sum(out_sizes)
    # the batched inputs, transposed into xs[k][lane] first (the entries of input i from offset[i])
    offset, n_xs, lines = {}, 0, []
    for arg, size in enumerate(sizes):
        if batched[arg] and size:
            offset[arg] = n_xs
            lines += [f"sk_get(in[{arg}], {size}, {j0}, xs + {n_xs} * SK_W);" for j0 in _tiles(size)]
            n_xs += size
    # SSA names of the slot values: sin and cos of one value share one reduction; those of an input
    # entry (most robot functions: sin q_i, cos q_i) are all computed first, in one loop
    version, value_of_input, trig_of, origin = {}, [None] * n, {}, {}
    for i, op in enumerate(ops):
        if op in _TRIG:
            v = (ins[i][0], version.get(ins[i][0], 0))
            value_of_input[i] = v
            trig_of.setdefault(v, set()).add(op)
        if op != ca.OP_OUTPUT:
            slot = outs[i][0]
            version[slot] = version.get(slot, 0) + 1
            if op == ca.OP_INPUT and batched[ins[i][0]]:
                origin[(slot, version[slot])] = offset[ins[i][0]] + ins[i][1]
    hoisted = {}      # xs entry -> its index in ts/tc (sin/cos of that input entry)
    for v in trig_of:
        if v in origin and origin[v] not in hoisted:
            hoisted[origin[v]] = len(hoisted)
    if hoisted:
        entries = ", ".join(str(e) for e in hoisted)
        lines.append(f"{{ static const int e[{len(hoisted)}] = {{ {entries} }}; "
                     f"sk_sincos_entries(xs, e, {len(hoisted)}, ts, tc, &bad); }}")
    # the finite constant each output entry holds (consts[o][entry]), as its slot holds it at that point
    held, consts = {}, {}
    for i, op in enumerate(ops):
        if op == ca.OP_CONST:
            held[outs[i][0]] = float(f.instruction_constant(i))
        elif op == ca.OP_OUTPUT:
            c = held.get(ins[i][0])
            if c is not None and math.isfinite(c):
                consts.setdefault(outs[i][0], {})[outs[i][1]] = c
        else:
            held.pop(outs[i][0], None)
    # the slots some instruction reads (an input entry read only by its hoisted sin/cos is not loaded; an
    # output entry in an all-constant tile at every width is written from the cv tables, not read from
    # its slot; the algorithm is in SSA form, schedule.algorithm: one slot per value)
    read = {s for i, op in enumerate(ops) if op not in (ca.OP_INPUT, ca.OP_CONST)
            and not (op in _TRIG and value_of_input[i] in origin)
            and not (op == ca.OP_OUTPUT and _constant_everywhere(consts, out_sizes, *outs[i])) for s in ins[i]}
    used, written, pairs, n_ops = set(), set(), {}, len(hoisted)
    for i, op in enumerate(ops):
        a = [f"w{s}" for s in ins[i]]
        if op in (ca.OP_INPUT, ca.OP_CONST) and outs[i][0] not in read:
            continue       # (not declared either: nothing reads it)
        if op == ca.OP_INPUT:
            slot = outs[i][0]
            arg, nz = ins[i]
            if batched[arg]:      # entry nz of input arg, all lanes
                lines.append(f"w{slot} = sk_ld(xs, {offset[arg] + nz});")
            else:                 # p: one value for every state
                lines.append(f"w{slot} = sk_set(in[{arg}][{nz}]);")
        elif op == ca.OP_OUTPUT:
            index, nz = outs[i]
            lines.append((index, nz, a[0]))    # written out below
            written.add(y_off[index] + nz)
            used.update(s for s in ins[i] if s in read)
            continue
        elif op == ca.OP_CONST:
            slot = outs[i][0]
            lines.append(f"w{slot} = sk_set({_c_double(float(f.instruction_constant(i)))});")
        elif op in _TRIG:
            slot = outs[i][0]
            v = value_of_input[i]
            if v in origin:
                lines.append(f"w{slot} = sk_ld({'ts' if op == ca.OP_SIN else 'tc'}, {hoisted[origin[v]]});")
            elif len(trig_of[v]) == 2:
                if v not in pairs:
                    pairs[v] = len(pairs)
                    p = pairs[v]
                    lines.append(f"sk_sincos({a[0]}, &s{p}, &c{p}, &bad);")
                    n_ops += 1
                lines.append(f"w{slot} = {_TRIG[op]}{pairs[v]};")
            else:
                lines.append(f"w{slot} = sk_{'sin' if op == ca.OP_SIN else 'cos'}({a[0]}, &bad);")
                n_ops += 1
        elif op in _VECTOR:
            slot = outs[i][0]
            expr = _VECTOR[op].format(a=a[0], b=a[1] if len(a) > 1 else "")
            lines.append(f"w{slot} = {expr};")
            n_ops += 1
        elif op in _LANEWISE_1:
            slot = outs[i][0]
            lines.append(f"SK_LANEWISE1(w{slot}, {_LANEWISE_1[op]}, {a[0]});")
            n_ops += 1
        elif op in _LANEWISE_2:
            slot = outs[i][0]
            lines.append(f"SK_LANEWISE2(w{slot}, {_LANEWISE_2[op]}, {a[0]}, {a[1]});")
            n_ops += 1
        else:
            raise Unsupported(_OP_NAMES.get(op, str(op)))
        used.update(s for s in (ins[i] if op not in (ca.OP_INPUT, ca.OP_CONST) else ()) if s in read)
        used.add(outs[i][0])
    if written != set(range(n_y)):
        raise Unsupported("output (not every entry written)")
    # the lanes with a NaN or an infinity in an output or in a (batched) input: the inputs are in xs,
    # in cache, so this costs a few vector operations (the single-state functions check both too)
    lines, tables = _outputs(lines, consts, out_sizes)
    # the not-finite lanes of the outputs (found as their tiles were put), and those of the (batched)
    # inputs from xs, in cache
    lines.append(f"*not_finite = {' | '.join(['sk_lanes_of((skm)(nf != nf))'] + ([f'sk_not_finite(xs, {n_xs})'] if n_xs else []))};")
    slots = sorted(used)
    decl = tables + [f"SK_ALIGNED double xs[{max(n_xs, 1)} * SK_W];", "skv nf = sk_zero();"]
    if hoisted:
        decl.append(f"SK_ALIGNED double ts[{len(hoisted)} * SK_W], tc[{len(hoisted)} * SK_W];")
    decl += [f"skv {', '.join(f'w{s}' for s in slots[j:j + 16])};" for j in range(0, len(slots), 16)]
    if pairs:
        decl.append(f"skv {', '.join(f's{p}, c{p}' for p in range(len(pairs)))};")
    if trig_of:     # the lanes whose sin/cos argument is beyond the vector reduction: redone by libm
        decl.append("skm bad = sk_iset(0);")
        lines.append("return sk_lanes_of(bad);")
    else:
        lines.append("return 0;")
    return ["  " + line for line in decl + lines], n_ops


#: the vector widths a kernel's text serves (SK_W: AVX-512, AVX2, the base)
WIDTHS = (2, 4, 8)


def _constant_tile(consts, out_sizes, o, i, w):
    """Whether the tile of width ``w`` from entry ``i`` of output ``o`` is whole and all constant (``consts``:
    the finite constant entries, ``consts[o][entry]``)."""
    return i + w <= out_sizes[o] and all(k in consts.get(o, ()) for k in range(i, i + w))


def _constant_everywhere(consts, out_sizes, o, nz):
    """Whether entry ``nz`` of output ``o`` lies in an all-constant tile at every width (never read from its
    slot: written from the cv table)."""
    return all(_constant_tile(consts, out_sizes, o, nz - nz % w, w) for w in WIDTHS)


def _outputs(lines, consts, out_sizes):
    """The output instructions of ``lines`` (``(output, entry, value)``) as C, with the tables of the
    outputs' constant entries (``consts[o][entry]``, the finite ones).

    A tile of ``SK_W`` entries of an output is put into the caller's rows right after the instruction of
    its last entry (``sk_tile``: the ``SK_W`` vectors transposed in registers, one vector store per row),
    so the stores into the rows run beside the computation instead of in a pass of their own after it,
    and no entry goes through memory on the way. A tile whose entries are all constant (a regressor's
    zeros) is one vector of the constants written into every row (``sk_ctile``: no transpose); those
    tiles are spread evenly over the kernel. The tiles depend on ``SK_W`` (the kernel's text serves
    every width), so a put is ``if (SK_W == w) ...`` (a compile-time constant). Every entry that is not a
    finite constant is checked on the way: ``nf += w * 0`` (one FMA) is NaN in the lanes where ``w`` is
    NaN or infinite; once per value (a value in several entries, e.g. both halves of a symmetric matrix:
    21 of the 146 checks of the Panda's ``rnea_derivatives``)."""
    def constant_tile(o, i, w):
        return _constant_tile(consts, out_sizes, o, i, w)

    # the rows of each output (a local copy of the pointer: a store into the rows could alias out[])
    tables = [f"double *const {', *const '.join(f'r{o} = out[{o}]' for o in range(len(out_sizes)))};"]
    for o, m in enumerate(out_sizes):
        c = consts.get(o, {})
        if any(constant_tile(o, i, w) for w in WIDTHS for i in range(0, m, w)):
            values = ", ".join(_c_double(c.get(k, 0.0)) for k in range(m))
            tables.append(f"static const double cv{o}[{m}] = {{ {values} }};")

    # each tile that is not all constant is put right after the output instruction of its last entry
    value, last = {}, {}
    for pos, line in enumerate(lines):
        if isinstance(line, tuple):
            o, nz = line[0], line[1]
            value[(o, nz)] = line[2]
            for w in WIDTHS:
                if not constant_tile(o, nz - nz % w, w):
                    last[(o, w, nz - nz % w)] = pos
    after = {}
    for (o, w, i), pos in last.items():
        m = out_sizes[o]
        t = [value[(o, k)] for k in range(i, min(i + w, m))] + ["sk_zero()"] * max(0, i + w - m)
        after.setdefault(pos, []).append(f"if (SK_W == {w}) {{ skv t_[{w}] = {{ {', '.join(t)} }}; "
                                         f"sk_tile(r{o}, {m}, {i}, t_); }}")
    for w in WIDTHS:
        tiles = [(o, i) for o, m in enumerate(out_sizes) for i in range(0, m, w) if constant_tile(o, i, w)]
        for j, (o, i) in enumerate(tiles):
            pos = (j + 1) * len(lines) // (len(tiles) + 1)
            after.setdefault(pos, []).append(f"if (SK_W == {w}) sk_ctile(r{o}, {out_sizes[o]}, {i}, cv{o} + {i});")
    text, checked = [], set()
    for pos, line in enumerate(lines):
        if not isinstance(line, tuple):
            text.append(line)
        elif line[1] not in consts.get(line[0], ()) and line[2] not in checked:   # w * 0 is NaN (one FMA)
            checked.add(line[2])
            text.append(f"nf += {line[2]} * sk_zero();")
        text += after.get(pos, [])
    return text, tables


def _tiles(m):
    """The first entries of the tiles of SK_W entries of a row of m: 0, 8, 16, ... (8 = the widest SK_W;
    sk_get does 8 // SK_W vector tiles each)."""
    return list(range(0, m, 8))


def _c_double(x: float) -> str:
    """A C double literal that reads back as exactly ``x`` (17 significant digits)."""
    if x != x or x in (float("inf"), float("-inf")):
        return {"inf": "HUGE_VAL", "-inf": "-HUGE_VAL"}.get(repr(x), "NAN")
    text = "%.17g" % x
    if "e" not in text and "." not in text and "n" not in text:
        text += ".0"
    return text


def kernels(exported, name) -> list[Kernel]:
    """The kernel of every exported function (in export order)."""
    return [kernel(e.c_function(f"{name}_{e.key}"), e.key, [a != "p" for a in e.in_names]) for e in exported]


#: names the kernel include file defines once per instruction set (suffixed by SK_ID)
HELPERS = ("skv", "skm", "sku", "sk_set", "sk_iset", "sk_uset", "sk_zero", "sk_one", "sk_ld", "sk_st",
           "sk_transpose", "sk_get", "sk_tile", "sk_ctile", "sk_and", "sk_sel", "sk_nonzero", "sk_fabs", "sk_copysign",
           "sk_sign", "sk_fmin", "sk_fmax", "sk_sqrt", "sk_ksin", "sk_kcos", "sk_sincos", "sk_sincos_entries",
           "sk_stream", "sk_sin", "sk_cos", "sk_lanes_of", "sk_not_finite")
#: a thread gets at least this many states (starting and joining a thread costs ~30 us, a state 10-100 ns)
MIN_PER_THREAD = 4096


def transpose_stages(w: int) -> list:
    """The shuffles that transpose w vectors of w lanes in place: per stage h = 1, 2, 4, ... the pairs
    (i, i + h) with their masks into the concatenation (u_i, u_j): the off-diagonal h x h blocks swap."""
    stages, h = [], 1
    while h < w:
        pairs = []
        for i in range(w):
            if not i & h:
                pairs.append((i, i | h, [p if not p & h else w + p - h for p in range(w)],
                              [p + h if not p & h else w + p for p in range(w)]))
        stages.append(pairs)
        h *= 2
    return stages


def render_batch(ctx, exported) -> dict:
    """``{NAME_batch.c, NAME_kernels.inc}`` for the C context ``ctx`` (``functions`` as in :mod:`.c`).

    With ``--precision single`` (``ctx["real"]`` float) there are no vector kernels and no
    ``NAME_kernels.inc``: the batch runs the float single-state function per state, over threads
    (the kernels compute in double; a float32 pipeline on a desktop CPU uses the double export's
    ``NAME_<key>_batch_f32`` instead: float in and out, as fast, more accurate)."""
    name = ctx["name"]
    single = ctx["real"] != "double"
    if single:
        ks = [Kernel(e.key, sum(e.in_sizes), sum(o.size for o in e.outputs),
                     reason="--precision single (the kernels compute in double)") for e in exported]
    else:
        ks = kernels(exported, name)
    functions = [dict(f, kernel=k) for f, k in zip(ctx["functions"], ks)]
    bctx = dict(ctx, functions=functions, helpers=HELPERS, min_per_thread=MIN_PER_THREAD,
                large_ops=c_target.LARGE_FUNCTION, large_function=f"{c_target.LARGE_FUNCTION:,}",
                transposes={w: transpose_stages(w) for w in (2, 4, 8)}, vectors=not single,
                max_in=max(len(f["inputs"]) for f in functions),
                max_n_out=max(f["n_out"] for f in functions),
                max_x=max(k.n_x for k in ks), max_y=max(k.n_y for k in ks))
    files = {f"{name}_batch.c": render("c_batch.c.j2", "c", **bctx)}
    if not single:
        files[f"{name}_kernels.inc"] = render("c_batch_kernels.inc.j2", "c", **bctx)
    return files
