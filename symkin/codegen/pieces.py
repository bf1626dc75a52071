"""A large function's straight-line C cut into pieces (docs/codegen.md, "Large functions").

CasADi writes an SX function as one C function: ~2,000 local slots ``aNNNN`` (reused by later values), every
input read as ``arg[i]? arg[i][k] : 0`` and every output stored as ``if (res[o]!=0) res[o][k]=aNNNN;``. For a
large function (talos's ``rnea_derivatives``, 35,160 SX instructions) GCC keeps most of the slots on the stack
and reloads ``res[o]`` before each of the 1,782 tests. :func:`split` rewrites the body of such a unit's
``casadi_f0`` as consecutive ``noinline`` functions of about :data:`STATEMENTS` statements each: a value live
across a cut is ``w[v]`` in one array from its last write in a piece on (and read there by the next pieces), a
value used within one piece only stays a local, inputs and outputs are ``restrict`` pointers without tests
(the unit's one caller, the wrapper in ``NAME.c``, passes every input and output; ``casadi_f0`` returns 1 when
one is null, before the pieces run); a statement whose value nothing reads (an angle whose sin and cos were
hoisted, :mod:`.trig`) is left out. The arithmetic, its order and its operands are CasADi's: the results are
bit for bit the same (bench/bench_large_unit.py checks it on talos; bench/README.md, "Large units in pieces").

The pieces are written twice: as above, and with each product read once by a sum fused into that sum
(:func:`fuse`: a fused multiply-add, one rounding instead of two), compiled for AVX2 + FMA and run where the CPU
has them (:data:`FMA_PRELUDE`); talos's ``rnea_derivatives`` 0.61 -> 0.46 of Pinocchio's time,
``aba_derivatives`` 0.52 -> 0.43. Those results differ from CasADi's in the last bits (talos: 4e-16 and 1e-13
relative to the largest entry).
"""
from __future__ import annotations

import re

#: the statements of one piece (talos: ``rnea_derivatives`` 16 pieces, ``aba_derivatives``' CasADi part 27)
STATEMENTS = 2_200

_BODY = re.compile(r"SYMKIN_LARGE static int casadi_f0\(const casadi_real\*\* arg, casadi_real\*\* res, "
                   r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n(.*?)\n  return 0;\n\}", re.S)
_SLOT = re.compile(r"\ba(\d+)\b")
_ASSIGN = re.compile(r"  a(\d+)=(.*)")
_INPUT = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_OUTPUT = re.compile(r"if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]")
_PROLOG = ("  casadi_real symkin_", "  symkin_x[", "  symkin_sincos(")     # the hoisted sin/cos (.trig)


def _reads_writes(line):
    m = _ASSIGN.match(line)
    if m:
        return {int(v) for v in _SLOT.findall(m.group(2))}, {int(m.group(1))}
    return {int(v) for v in _SLOT.findall(line)}, set()


def liveness(parts):
    """For consecutive pieces (lists of CasADi statements): per piece, the slots it writes, the slots live on
    entry (read before any later write, in it or after it) and live on exit; ``(written, live_in, live_out)``."""
    exposed, written = [], []                  # per piece: slots read before written, slots written
    for p in parts:
        u, w = set(), set()
        for ln in p:
            r, d = _reads_writes(ln)
            u |= r - w
            w |= d
        exposed.append(u)
        written.append(w)
    live_in, live_out, after = [set()] * len(parts), [set()] * len(parts), set()
    for i in range(len(parts) - 1, -1, -1):
        live_out[i] = after
        live_in[i] = after = exposed[i] | (after - written[i])
    return written, live_in, live_out


#: the pieces' copy with fused multiply-adds: its attribute and when it runs (:func:`split`)
FMA_PRELUDE = r"""/* The pieces twice: as CasADi wrote them, and with each product whose one use is a sum fused into a
   fused multiply-add (SYMKIN_FMA: one rounding instead of two), compiled for AVX2 + FMA (VEX encoding:
   three-operand instructions, no register copies). The fused copy runs where the CPU has FMA: always when the
   compiler's target has it (__FP_FAST_FMA), else chosen at run time on x86-64 (-DSYMKIN_NO_DISPATCH: never) */
#if defined(__FP_FAST_FMA@F@)
#define SYMKIN_PIECES_FMA 1
#define SYMKIN_FMA_TARGET
#define SYMKIN_HAS_FMA 1
#elif defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(SYMKIN_NO_DISPATCH)
#define SYMKIN_PIECES_FMA 1
#define SYMKIN_FMA_TARGET __attribute__((target("avx2,fma")))
#define SYMKIN_HAS_FMA (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
#endif
#define SYMKIN_FMA(x, y, z) __builtin_fma@F@(x, y, z)"""

_ATOM = r"a\d+|symkin_(?:sin|cos)\[\d+\]|-?\d+\.?\d*(?:[eE][+-]?\d+)?f?"
_PRODUCT = re.compile(rf"\(({_ATOM})\*({_ATOM})\);")
_SUM = re.compile(rf"\(({_ATOM})([+-])({_ATOM})\);")


def fuse(piece, live_out):
    """The CasADi statements ``piece`` with each product ``aX=(P*Q);`` whose value is read once, by a sum or
    difference of the same piece (``(aX+R)``, ``(R+aX)``, ``(aX-R)``, ``(R-aX)``), P and Q unchanged in between,
    and not live after the piece (``live_out``), folded into that statement as ``SYMKIN_FMA(P,Q,R)`` (``-(R)``,
    ``-(P)`` for the differences); at most one product per sum. Slots are matched as CasADi names them (``a005``
    or ``a0005``: as many digits as the function's slots need)."""
    defs, reads, uses, intact = {}, {}, {}, {}      # slot -> its current definition; per definition: reads, ...
    products = {}                                   # a product's definition -> its operands (P, Q)
    lines = list(piece)
    for n, ln in enumerate(lines):
        r, d = _reads_writes(ln)
        for v in r:
            i = defs.get(v)
            if i is None:
                continue
            reads[i] = reads.get(i, 0) + 1
            uses[i] = n
            if i in products:                       # the product's operands still hold what it read
                intact[i] = all(defs.get(int(t[1:]), -1) < i for t in products[i] if t[0] == "a")
        for v in d:
            defs[v] = n
        m = _PRODUCT.fullmatch(_ASSIGN.match(ln).group(2)) if d else None
        if m:
            products[n] = m.groups()
    final = set(defs.values())
    drop, fused = set(), {}
    for i, n in uses.items():
        if reads[i] != 1 or not intact.get(i) or n in fused:
            continue
        slot = _ASSIGN.match(lines[i]).group(1)         # as CasADi wrote it: as many digits as its slots need
        v = int(slot)
        if i in final and v in live_out:
            continue
        a = _ASSIGN.match(lines[n])
        m = _SUM.fullmatch(a.group(2)) if a else None
        if not m:
            continue
        x, sign, y = m.groups()
        p, q = products[i]
        me = f"a{slot}" if f"a{slot}" in (x, y) else None
        if me is None or x == y:
            continue
        if x == me:                                 # P Q + y, P Q - y (-(y): y may be a negative constant)
            rhs = f"SYMKIN_FMA({p},{q},{y})" if sign == "+" else f"SYMKIN_FMA({p},{q},-({y}))"
        else:                                       # x + P Q, x - P Q
            rhs = f"SYMKIN_FMA({p},{q},{x})" if sign == "+" else f"SYMKIN_FMA(-({p}),{q},{x})"
        fused[n] = f"  a{a.group(1)}={rhs};"
        drop.add(i)
    return [fused.get(n, ln) for n, ln in enumerate(lines) if n not in drop]


def _piece_code(p, live_in, live_out):
    """The statements ``p`` of one piece (CasADi's slots) as the piece's code: the values live across a cut read
    and written in ``w``, the others locals; ``(code, locals)``."""
    last = {v: n for n, ln in enumerate(p) for v in _reads_writes(ln)[1]}
    where = {v: f"w[{v}]" for v in live_in}               # the slot a read of v refers to
    code, local = [], set()
    for n, ln in enumerate(p):
        ln = _OUTPUT.sub(r"r\1[\2]", _INPUT.sub(r"x\1[\2]", ln))
        a = _ASSIGN.match(ln)
        rhs = _SLOT.sub(lambda y: where.get(int(y.group(1)), y.group(0)), a.group(2) if a else ln)
        if a:
            v = int(a.group(1))
            where[v] = f"w[{v}]" if last[v] == n and v in live_out else f"a{v:04d}"
            local |= {v} if where[v][0] == "a" else set()
            ln = f"  {where[v]}={rhs}"
        else:
            ln = rhs
        code.append(ln)
    decl = ["  casadi_real " + ", ".join(f"a{v:04d}" for v in sorted(local)[k:k + 12]) + ";"
            for k in range(0, len(local), 12)]
    return decl + code


def split(text: str, statements: int | None = None, real: str = "double") -> str:
    """The unit ``text`` (CasADi's C of one function, its ``casadi_f0`` marked ``SYMKIN_LARGE``) with that body
    cut into pieces of ``statements`` (default :data:`STATEMENTS`) statements, and those pieces again with fused
    multiply-adds (:func:`fuse`, :data:`FMA_PRELUDE`); ``text`` itself when it has no more than one piece's.
    ``real``: ``casadi_real`` (``double`` or ``float``)."""
    statements = STATEMENTS if statements is None else statements
    m = _BODY.search(text)
    if m is None:
        raise ValueError("a large unit without CasADi's casadi_f0 body")
    lines = m.group(1).split("\n")
    prolog = [ln for ln in lines if ln.startswith(_PROLOG)]
    body = [ln for ln in lines if not ln.startswith(("  casadi_real a", *_PROLOG))]
    if len(body) <= statements:
        return text
    parts = [body[i:i + statements] for i in range(0, len(body), statements)]
    written, live_in, live_out = liveness(parts)
    joined = "\n".join(body)
    ins = sorted({int(a) for a in re.findall(r"arg\[(\d+)\]", joined)})
    outs = sorted({int(o) for o in re.findall(r"res\[(\d+)\]", joined)})
    params = ", ".join([f"const casadi_real* restrict x{a}" for a in ins] + [f"casadi_real* restrict r{o}" for o in outs]
                       + ["const casadi_real* restrict symkin_sin", "const casadi_real* restrict symkin_cos",
                          "casadi_real* restrict w"])
    call = ", ".join([f"arg[{a}]" for a in ins] + [f"res[{o}]" for o in outs] + ["symkin_sin", "symkin_cos", "w"])
    width = 1 + max((v for ln in body for v in map(int, _SLOT.findall(ln))), default=0)
    plain, fma = [], []
    for i, p in enumerate(parts):
        live, kept = set(live_out[i]), []      # a value no later statement reads (e.g. an angle whose sin and cos
        for ln in reversed(p):                 # were hoisted) is left out: CasADi's statements have no side effects
            r, d = _reads_writes(ln)
            if d and not d & live:
                continue
            live = (live - d) | r
            kept.append(ln)
        p = kept[::-1]
        plain.append("\n".join([f"SYMKIN_LARGE static __attribute__((noinline)) void casadi_f0_{i}({params}) {{"]
                               + _piece_code(p, live_in[i], live_out[i]) + ["}"]))
        fma.append("\n".join([f"SYMKIN_LARGE SYMKIN_FMA_TARGET static __attribute__((noinline)) void "
                              f"casadi_f0_fma_{i}({params}) {{"]
                             + _piece_code(fuse(p, live_out[i]), live_in[i], live_out[i]) + ["}"]))
    if not prolog:
        prolog = ["  casadi_real symkin_sin[1] = {0}, symkin_cos[1] = {0};"]   # no angles hoisted (single precision)
    guard = " || ".join([f"!arg[{a}]" for a in ins] + [f"!res[{o}]" for o in outs])
    entry = ["SYMKIN_LARGE static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
             "casadi_real* w0, int mem) {", f"  casadi_real w[{width}];"] + prolog
    entry += [f"  if ({guard}) return 1;"] if guard else []
    entry += ["#ifdef SYMKIN_PIECES_FMA", "  if (SYMKIN_HAS_FMA) {"]
    entry += [f"    casadi_f0_fma_{i}({call});" for i in range(len(parts))] + ["    return 0;", "  }", "#endif"]
    entry += [f"  casadi_f0_{i}({call});" for i in range(len(parts))] + ["  return 0;", "}"]
    prelude = FMA_PRELUDE.replace("__FP_FAST_FMA@F@", "__FP_FAST_FMAF" if real == "float" else "__FP_FAST_FMA")
    prelude = prelude.replace("__builtin_fma@F@", "__builtin_fmaf" if real == "float" else "__builtin_fma")
    at = m.start()                             # the pieces before CasADi's comment naming casadi_f0
    if text[:at].endswith("*/\n"):
        at = text.rindex("\n/*", 0, at) + 1
    return (text[:at] + prelude + "\n\n" + "\n\n".join(plain) + "\n\n#ifdef SYMKIN_PIECES_FMA\n" + "\n\n".join(fma)
            + "\n#endif\n\n" + text[at:m.start()] + "\n".join(entry) + text[m.end():])
