"""The C target: ``NAME.c`` (CasADi's code generator plus symkin's wrappers), ``NAME.h``, ``Makefile``.

The C API (documented in the generated header) is, for every exported function ``key``::

    int NAME_<key>(const double *in_1, ..., double *out_1, ...);                 /* one state  */
    long NAME_<key>_batch(long n_states, const double *in_1, ..., double *out_1, ..., int threads);
    long NAME_<key>_batch_f32(long n_states, const float *in_1, ..., float *out_1, ..., int threads);

(most functions have one output; ``rnea_derivatives`` and ``aba_derivatives`` have three; the
batch entry points, vector kernels and threads, are written by :mod:`.batch` into ``NAME_batch.c``)

with matrices stored row-major (C order, NumPy's default): the CasADi output is
transposed symbolically before generation, which costs nothing. The CasADi entry points
(``NAME_cs_<key>``, CasADi's own calling convention) are internal: ``static``
(:mod:`.linkage`). Return codes: 0 finite output, 1 an output entry not finite, -1 bad
arguments; a batch returns ``k + 1`` for the first state ``k`` whose output is not finite.
With ``precision="single"`` every ``double`` above is ``float`` (:data:`PRECISIONS`).
"""
from __future__ import annotations

import hashlib
import re

import casadi as ca

from . import pieces
from .operations import count_operations
from .linkage import internal
from .render import render
from .trig import hoist_trig

#: NAME_source_hash()'s value while the sources are hashed (see :func:`seal_sources`)
SOURCE_HASH_PLACEHOLDER = "0" * 64

CODEGEN_OPTIONS = {
    "with_header": False,      # symkin writes NAME.h from a template
    "with_export": False,      # no CASADI_SYMBOL_EXPORT decoration on the internal entry points
    "casadi_real": "double",
    "casadi_int": "long long int",
    "indent": 2,
    "main": False,
    "mex": False,
    "verbose": False,
}


#: ``--precision``: the C type, the unsigned integer of its bits and their exponent field
#: (all set: NaN or infinity). Single precision computes in float throughout: CasADi's code
#: with ``casadi_real`` float, and <tgmath.h> so that ``sin`` of a float is ``sinf``.
PRECISIONS = {
    "double": dict(real="double", bits="uint64_t", exponent_mask="0x7FF0000000000000ULL",
                   exponent_one="0x0010000000000000ULL", sign_bit="63", math_header="math.h"),
    "single": dict(real="float", bits="uint32_t", exponent_mask="0x7F800000UL",
                   exponent_one="0x00800000UL", sign_bit="31", math_header="tgmath.h"),
}


def sx_outputs(f: ca.Function) -> list:
    """The outputs of ``f`` as SX expressions of its symbolic inputs (what :func:`symmetric_outputs` and
    :func:`zero_entries` read; evaluate once and pass to both)."""
    ys = f(*f.sx_in())
    return list(ys) if isinstance(ys, (list, tuple)) else [ys]


def symmetric_outputs(f: ca.Function, ys=None) -> list[bool]:
    """Per output: a square matrix whose entries ``(i, j)`` and ``(j, i)`` are one SX node (``M``,
    ``M^-1``): the non-finite check of the C wrapper then reads its upper triangle only. ``ys``:
    :func:`sx_outputs` of ``f``, when already evaluated."""
    ys = sx_outputs(f) if ys is None else ys
    out = []
    for y in ys:
        n = y.shape[0]
        out.append(n > 1 and y.shape == (n, n) and all(ca.is_equal(y[i, j], y[j, i], 0)
                                                       for i in range(n) for j in range(i + 1, n)))
    return out


#: functions of more SX instructions than this are *large* (docs/codegen.md, "Large functions"): each is
#: written to a translation unit of its own, ``NAME_<key>.c`` (``make -j`` compiles them side by side),
#: marked ``SYMKIN_LARGE`` there (GCC compiles it at -Og: the -O3 passes on straight-line code of this size
#: take minutes of CPU and gain a few per cent; ``-DSYMKIN_LARGE_O3`` keeps the command line's level), and
#: its vector kernel is compiled only with ``-DSYMKIN_BATCH_LARGE`` (:mod:`.batch`)
LARGE_FUNCTION = 30_000
#: an output with at least this many structural zeros (entries its SX graph knows to be 0: talos's ``M``, 676 of
#: 1,296, its legs, arms and head being independent subtrees) is zeroed by one ``memset`` in the wrapper, and
#: CasADi's stores of those zeros, one line each, are left out (talos's ``M`` 10 % faster)
ZERO_FILL = 64


def zero_entries(f: ca.Function, ys=None) -> list[list[int]]:
    """For each output of ``f`` (dense), the indices of its structural zeros (in CasADi's storage order).
    ``ys``: :func:`sx_outputs` of ``f``, when already evaluated."""
    ys = sx_outputs(f) if ys is None else ys
    return [[i for i in range(o.nnz()) if o.nz[i].is_zero()] for o in ys]


def _drop_zero_stores(text, cs, zeros) -> tuple[str, list[bool]]:
    """CasADi's C ``text`` without the stores of the structural zeros ``zeros`` (per output; those with at least
    :data:`ZERO_FILL`) in the body of ``cs``; and for each output whether its stores were dropped (the wrapper then
    zeroes it first). An output whose stores are not all found as expected keeps them."""
    fill = [len(z) >= ZERO_FILL for z in zeros]
    if not any(fill):
        return text, fill
    head = re.search(rf"/\* {re.escape(cs)}:[^\n]*\*/\n(?:SYMKIN_LARGE )?static int casadi_f\d+\(", text)
    if head is None:
        return text, [False] * len(zeros)
    end = text.index("\n}\n", head.end())
    body = text[head.end():end]
    for k, z in enumerate(zeros):
        if not fill[k]:
            continue
        drop = set(z)
        kept, found = [], 0
        pattern = re.compile(rf"  if \(res\[{k}\]!=0\) res\[{k}\]\[(\d+)\]=\w+;")
        for line in body.split("\n"):
            m = pattern.fullmatch(line)
            if m and int(m.group(1)) in drop:
                found += 1
                continue
            kept.append(line)
        if found == len(drop):
            body = "\n".join(kept)
        else:
            fill[k] = False
    return text[:head.end()] + body + text[end:], fill


#: the signature of a large function's entry point (CasADi's), defined in its own unit and called from ``NAME.c``
UNIT_DECLARATION = "int {cs}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem)"


def casadi_body(exported, name: str, real: str = "double", split: bool = True) -> tuple[str, list[dict], dict]:
    """CasADi's generated C for all functions (row-major outputs; every function ``static``), their
    work sizes, and the translation units of the large functions (``{NAME_<key>.c: CasADi's C of that
    function}``, its entry point ``NAME_cs_<key>`` declared in the returned text). ``split=False``:
    every function in the one text (the large ones still marked ``SYMKIN_LARGE``)."""
    opts = dict(CODEGEN_OPTIONS, prefix=f"{name}_cs", casadi_real=real)
    cg = ca.CodeGenerator(f"{name}.c", opts)
    sizes, units, declarations = [], {}, []
    for e in exported:
        parts = e.minv_parts is not None
        f = (e.c_parts_function if parts else e.c_function)(f"{name}_cs_{e.key}")
        ys = None if parts else sx_outputs(f)
        size = {"sz_arg": max(int(f.sz_arg()), 1), "sz_res": max(int(f.sz_res()), 1),
                "sz_iw": max(int(f.sz_iw()), 1), "sz_w": max(int(f.sz_w()), 1),
                "ops": int(f.n_instructions()), "operations": count_operations(f).text(),
                "symmetric": symmetric_outputs(f, ys) if not parts else [False, False, True],
                "products": minv_products(f) if parts else []}
        zeros = [[] for _ in range(f.n_out())] if parts else zero_entries(f, ys)
        sizes.append(size)
        if split and size["ops"] > LARGE_FUNCTION:
            unit = ca.CodeGenerator(f"{name}_{e.key}.c", dict(opts, prefix=f"{name}_cs_{e.key}"))
            unit.add(f)
            text = _mark_large(internal(unit.dump()), name, e.key)
            cs = f"{name}_cs_{e.key}"
            text, size["zero_fill"] = _drop_zero_stores(text, cs, zeros)
            text, found = re.subn(rf"^static int {cs}\(const casadi_real\*\* arg, casadi_real\*\* res, "
                                  rf"casadi_int\* iw, casadi_real\* w, int mem\)",
                                  "SYMKIN_UNIT " + UNIT_DECLARATION.format(cs=cs), text, count=1, flags=re.M)
            if not found:
                raise ValueError(f"CasADi's C for {e.key}: its entry point {cs} was not found")
            units[f"{name}_{e.key}.c"] = pieces.split(_finish(text, real), real=real)   # its body in noinline pieces
            declarations.append("SYMKIN_UNIT " + UNIT_DECLARATION.format(cs=cs) + ";")
        else:
            cg.add(f)
            size["zeros"] = zeros
    text = internal(cg.dump())
    for e, size in zip(exported, sizes):
        if "zeros" in size:
            text, size["zero_fill"] = _drop_zero_stores(text, f"{name}_cs_{e.key}", size.pop("zeros"))
        size.setdefault("zero_fill", [False] * e.n_out)
    if not split:
        for e, size in zip(exported, sizes):
            if size["ops"] > LARGE_FUNCTION:
                text = _mark_large(text, name, e.key)
    if declarations:
        text = text.rstrip() + "\n\n/* the large functions, each in a translation unit of its own */\n" + "\n".join(declarations)
    return _finish(text, real), sizes, units


def _mark_large(text, name, key):
    text, found = re.subn(rf"(/\* {name}_cs_{re.escape(key)}:[^\n]*\*/\n)(static int casadi_f\d+\()",
                          r"\1SYMKIN_LARGE \2", text, count=1)
    if not found:
        raise ValueError(f"CasADi's C for {key}: its definition was not found")
    return text


def _finish(text, real):
    if real == "float":
        text = float_literals(text)
    else:
        text, _ = hoist_trig(text)   # the joint angles' sin/cos in one vectorised pass (.trig)
    return text.rstrip() + "\n"


_FLOATING = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)(?![\w.])")


def minv_products(f: ca.Function) -> list[dict]:
    """The two products ``out_k = -Minv X_k`` of a function of :meth:`Exported.c_parts_function` (outputs
    ``X_1, X_2`` sparse, ``Minv``): for each, the output it fills, the column pointers and rows of ``X_k``'s
    nonzeros (column-major) and where they start in the wrapper's scratch buffer."""
    out, offset = [], 0
    for k in range(2):
        sp = f.sparsity_out(k)
        out.append(dict(out=k, colptr=[int(x) for x in sp.colind()], row=[int(x) for x in sp.row()],
                        nnz=int(sp.nnz()), offset=offset))
        offset += int(sp.nnz())
    return out


def float_literals(code: str) -> str:
    """Every floating literal of CasADi's C as a float literal (``2.*a`` -> ``2.f*a``): with
    ``casadi_real`` float, the arithmetic then stays in float (no promotion to double)."""
    return _FLOATING.sub(lambda m: m.group(1) + "f", code)


def context_functions(exported, name, sizes):
    out = []
    for e, s in zip(exported, sizes):
        # p (the free parameters) is one vector shared by every state of a batch; the others are per state
        inputs = [dict(name=a, size=size, batched=(a != "p")) for a, size in zip(e.in_names, e.in_sizes)]
        # every output (offset: where it starts in one buffer holding them all, for the bench program)
        outputs, offset = [], 0
        s = dict(s)
        symmetric = s.pop("symmetric")
        zero_fill = s.pop("zero_fill")
        for o, sym, zf in zip(e.outputs, symmetric, zero_fill):
            outputs.append(dict(name=o.name, shape=list(o.shape), rows=o.rows, cols=o.cols, size=o.size,
                                vector=o.vector, offset=offset, symmetric=sym, zero_fill=zf))
            offset += o.size
        out.append(dict(key=e.key, c_name=f"{name}_{e.key}", cs_name=f"{name}_cs_{e.key}",
                        in_names=list(e.in_names), inputs=inputs, out_name=e.out_name, out_shape=list(e.out_shape),
                        rows=e.rows, cols=e.cols, out_size=e.out_size, summary=e.summary,
                        vector=len(e.out_shape) == 1, outputs=outputs, n_out=len(outputs),
                        out_names=[o.name for o in e.outputs], total_out=offset, **s))
    return out


def render_c(ctx, casadi_text, ik=None, ik_all=None, units=None) -> dict:
    """``{filename: text}`` of the C target. ``ik``, ``ik_all``: the IK fragment dicts or None;
    ``units``: the large functions' translation units of :func:`casadi_body`."""
    name = ctx["name"]
    units = units or {}
    ops = {f"{name}_{f['key']}.c": f["ops"] for f in ctx["functions"]}
    # the largest first: make -j starts them first and the small ones fill in (the build's wall time)
    large = sorted(units, key=lambda u: -ops.get(u, 0))
    objects = ([u[:-2] + ".o" for u in large] + [f"{name}_batch.o", f"{name}.o"]
               + ([f"{name}_ik.o"] if ik else []) + ([f"{name}_ik_all.o"] if ik_all else []))
    files = {
        f"{name}.h": render("c_header.h.j2", "c", ik_h=(ik or {}).get("h", ""), ik_all_h=(ik_all or {}).get("h", ""),
                            **ctx),
        f"{name}.c": render("c_source.c.j2", "c", casadi_code=casadi_text, large_function=f"{LARGE_FUNCTION:,}", **ctx),
        f"{name}_bench.c": render("c_bench.c.j2", "c", **ctx),
        "Makefile": render("Makefile.j2", "hash", objects=objects, **ctx),
        "CMakeLists.txt": render("CMakeLists.txt.j2", "hash", sources=[o[:-2] + ".c" for o in objects],
                                 cmake_version=cmake_version(ctx["symkin_version"]), **ctx),
    }
    for unit in large:
        key = unit[len(name) + 1:-2]
        files[unit] = render("c_large_unit.c.j2", "c", casadi_code=units[unit], key=key, ops=f"{ops[unit]:,}",
                             large_function=f"{LARGE_FUNCTION:,}", **ctx)
    if ik:
        files[f"{name}_ik.c"] = render("c_ik_unit.c.j2", "c", ik_c=ik["c"], **ctx)
    if ik_all:
        files[f"{name}_ik_all.c"] = ik_all["c"]
    return files


def cmake_version(version: str) -> str:
    """The leading ``major.minor.patch`` numbers of a version string (CMake's ``project(VERSION)``)."""
    m = re.match(r"\d+(\.\d+){0,3}", version)
    return m.group(0) if m else "0"


def library_sources(files: dict, name: str) -> list:
    """The generated files ``libNAME.so`` is built from (``.c``/``.h``/``.inc``, not the extension or
    the benchmark), sorted by name."""
    skip = {f"_{name}_ext.c", f"{name}_bench.c"}
    return sorted(f for f in files if f.endswith((".c", ".h", ".inc")) and f not in skip)


def source_hash(files: dict, name: str) -> str:
    """sha256 over the library's sources (name, NUL, text, NUL for each, in name order), with the
    value that ``NAME_source_hash()`` returns written as 64 zeros."""
    h = hashlib.sha256()
    seal = _seal_line(name, SOURCE_HASH_PLACEHOLDER)
    for f in library_sources(files, name):
        text = files[f]
        if f == f"{name}.c":
            text = text.replace(_seal_line(name, _sealed_value(text, name)), seal)
        h.update(f.encode() + b"\0" + text.encode("utf-8") + b"\0")
    return h.hexdigest()


def seal_sources(files: dict, name: str) -> str:
    """Write the hash of the library's sources into ``NAME.c`` (``NAME_source_hash()``, rendered
    with the placeholder); returns it. The Python module checks it when it loads the library."""
    digest = source_hash(files, name)
    text = files[f"{name}.c"]
    seal = _seal_line(name, SOURCE_HASH_PLACEHOLDER)
    if text.count(seal) != 1:
        raise AssertionError(f"{name}.c: expected one {seal!r}")
    files[f"{name}.c"] = text.replace(seal, _seal_line(name, digest))
    return digest


def _seal_line(name, value):
    return f'const char *{name}_source_hash(void) {{ return "{value}"; }}'


def _sealed_value(text, name):
    start = f'const char *{name}_source_hash(void) {{ return "'
    i = text.find(start)
    return text[i + len(start):i + len(start) + 64] if i >= 0 else SOURCE_HASH_PLACEHOLDER
