"""How a large function's C is compiled, ordered and cut, measured on an export (a design study; ``pieces`` adopted).

A function of more than 30,000 SX instructions (talos's ``rnea_derivatives`` and ``aba_derivatives``) is
written by CasADi's code generator into a translation unit of its own, ``NAME_KEY.c``, compiled at ``-Og``
(docs/codegen.md, "Large functions"). This script rebuilds that one unit of an existing export in several
ways, links each into a program that calls the public ``NAME_KEY`` (the wrapper of ``NAME.o`` unchanged),
checks every output entry against the export's own build, and times them in alternating runs next to
Pinocchio's harness (best window of each run; the ratios are what to read on a loaded machine):

* ``og``: the export's unit as it is (``-Og``);
* ``o1_strict``: ``-O1 -fstrict-aliasing`` (the level ``-Og`` leaves out that matters here: GCC's dominator
  pass threads the output pointers' repeated null tests ``if (res[k]!=0)`` once it knows the stores through
  them cannot change them, and the function becomes a few long basic blocks);
* ``o1_nodom``: the same with ``-fno-tree-dominator-opts`` (which shows where ``o1_strict``'s gain comes from);
* ``scheduled``: the body rewritten from the SX algorithm in :mod:`symkin.codegen.schedule`'s order (the batch
  kernels' list scheduling for register pressure), one ``const`` local per value, the output pointers'
  null tests kept, ``-Og`` (for a unit that is the whole exported function, e.g. ``rnea_derivatives``; the unit
  of ``aba_derivatives`` holds only its CasADi part, which the export's ``.casadi`` file does not have);
* ``split``: CasADi's body cut into ``--pieces`` functions that copy their live values from and to an array,
  ``-O1 -fstrict-aliasing`` (smaller basic blocks for the register allocator); ``split_o2`` the same at ``-O2``;
* ``nonull_og``, ``nonull_o2``: one function, the pointer tests left out (inputs and outputs through ``restrict``
  pointers), ``-Og`` or ``-O2``;
* ``pieces``: what the export now writes (:mod:`symkin.codegen.pieces`): pieces of ``--statements`` statements
  whose values live across a cut stay in one array, read and written there, no pointer tests, ``-Og``;
  ``pieces_o2`` the same at ``-O2``;
* ``og_avx2``, ``og_avx2fma``, ``og_avx512`` (the command line's ``-O3`` with those instruction sets, the bodies still ``-Og``), ``o2_avx2fma``,
  ``o1_avx2fma``, ``o2_avx2``: the export's unit as it is, compiled for AVX2 (+ FMA: GCC contracts a product
  and a sum into one fused multiply-add) or AVX-512 at those levels (what the instruction set alone does;
  the export's own fused copy of the pieces, :func:`symkin.codegen.pieces.fuse`, is in its unit already).

The variants other than ``og`` rewrite CasADi's body as one function, so give the export of an earlier symkin
(one whose units are not cut yet, e.g. a worktree at 6563ff2): its ``og`` is the old unit, its ``pieces`` the new.

For each it prints the CPU seconds of the compile, the size of the stack frame, how many instructions
address the stack (spill traffic), and the time per call. Results: bench/README.md ("Large units: compile
level, order, splitting").

    python bench/bench_codegen.py --c-only --robots talos      # once: the export in bench/.cache/export/talos
    python bench/bench_large_unit.py --export bench/.cache/export/talos --function rnea_derivatives \\
        --harness bench/.cache/pinocchio_harness-<key>
"""
from __future__ import annotations

import argparse
import re
import resource
import subprocess
import sys
from pathlib import Path

import casadi as ca

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from symkin.codegen import pieces, schedule   # noqa: E402
from symkin.codegen.pieces import liveness   # noqa: E402
from symkin.codegen.operations import INFIX   # noqa: E402

PINOCCHIO = {"rnea_derivatives": "computeRNEADerivatives", "aba_derivatives": "computeABADerivatives"}

MAIN = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "@NAME@.h"
#define POOL 64
#define WINDOWS 50
static double in_[@NIN@][POOL * @NQ@];
static double out_[@NOUT@];
static double sink_;
static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}
#define CALL(k) @NAME@_@KEY@(@ARGS@)
int main(int argc, char **argv) {
  long iters = argc > 1 ? atol(argv[1]) : 20000, k, w, per;
  unsigned long long s = 88172645463325252ULL;
  double t0, best = 1e300;
  int a, i;
  for (a = 0; a < @NIN@; ++a)
    for (i = 0; i < POOL * @NQ@; ++i) {
      s ^= s << 13; s ^= s >> 7; s ^= s << 17;
      in_[a][i] = ((double)(s >> 11) / 9007199254740992.0) * 2.0 - 1.0;
    }
  if (argc > 2) {                       /* check mode: every output entry of three states */
    for (k = 0; k < 3; ++k) {
      CALL(k);
      for (i = 0; i < @NOUT@; ++i) printf("%.17g\n", out_[i]);
    }
    return 0;
  }
  per = iters / WINDOWS > 0 ? iters / WINDOWS : 1;
  for (k = 0; k < 1000; ++k) CALL(k);
  for (w = 0; w < WINDOWS; ++w) {
    t0 = now_ns();
    for (k = 0; k < per; ++k) { CALL(k); sink_ += out_[7]; }
    t0 = (now_ns() - t0) / (double)per;
    if (t0 < best) best = t0;
  }
  printf("%.1f\n", best);
  return sink_ == 12345.678;
}
"""


def _body(src):
    """The match of casadi_f0's body in a large unit's text."""
    m = re.search(r"SYMKIN_LARGE static int casadi_f0\([^)]*\) \{\n(.*?)\n  return 0;\n\}", src, re.S)
    if m is None:
        raise SystemExit("not a large unit of CasADi's code as one function (casadi_f0 not found; an export of this "
                         "symkin cuts it into pieces: give an export of an earlier one, e.g. of a worktree at 6563ff2)")
    return m


def scheduled(src, f):
    """The unit with casadi_f0's body written from the scheduled SSA algorithm of ``f`` (``NAME_KEY.casadi``: the
    exported function, dense outputs; not the C-only parts a unit may hold instead, e.g. ``aba_derivatives``')."""
    m = _body(src)
    count = re.search(r"\(([\d,]+) SX instructions\)", src)
    if count is None or int(count.group(1).replace(",", "")) != f.n_instructions():
        raise SystemExit(f"scheduled: the unit is not the SX function of the .casadi file ({f.n_instructions()} "
                         f"instructions): leave it out of --variants")
    prolog = [ln for ln in m.group(1).split("\n") if ln.startswith(("  casadi_real symkin_", "  symkin_x[", "  symkin_sincos("))]
    entry = {}                                    # input entry -> its index in symkin_x (the hoisted sin/cos)
    for ln in prolog:
        x = re.match(r"  symkin_x\[(\d+)\]=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;", ln)
        if x:
            entry[(int(x.group(2)), int(x.group(3)))] = int(x.group(1))
    stored = {(int(o), int(e)) for o, e in re.findall(r"res\[(\d+)\]\[(\d+)\]=", m.group(1))}
    nodes = schedule._nodes(f)
    ops = {**INFIX, ca.OP_INV: "1. / {a}", ca.OP_SIN: "sin({a})", ca.OP_COS: "cos({a})", ca.OP_SQRT: "sqrt({a})",
           ca.OP_FABS: "fabs({a})", ca.OP_SIGN: "casadi_sign({a})"}     # CasADi's unit defines casadi_sign when used
    name, lines = {}, []
    for k in schedule.schedule(nodes):
        op, args, extra = nodes[k]
        if op == ca.OP_CONST:
            if extra != extra or abs(extra) == float("inf"):
                raise SystemExit("a constant that is not finite is not written by this study")
            name[k] = f"({float(extra)!r})"
        elif op == ca.OP_INPUT:
            lines.append(f"  const casadi_real v{k}=arg[{extra[0]}][{extra[1]}];")
            name[k] = f"v{k}"
        elif op == ca.OP_OUTPUT:                      # the export writes dense outputs row-major
            o, nz = extra
            rows, cols = f.size1_out(o), f.size2_out(o)
            at = (nz % rows) * cols + nz // rows
            if (o, at) in stored:                     # CasADi's code leaves out the zeros the wrapper clears
                lines.append(f"  if (res[{o}]!=0) res[{o}][{at}]={name[args[0]]};")
        else:
            src_entry = nodes[args[0]][2] if nodes[args[0]][0] == ca.OP_INPUT else None
            if op in (ca.OP_SIN, ca.OP_COS) and tuple(src_entry or ()) in entry:
                expr = f"symkin_{'sin' if op == ca.OP_SIN else 'cos'}[{entry[tuple(src_entry)]}]"
            elif op in ops:
                expr = ops[op].format(a=name[args[0]], b=name[args[1]] if len(args) > 1 else "")
            else:
                raise SystemExit(f"operation {op} is not written by this study")
            lines.append(f"  const casadi_real v{k}={expr};")
            name[k] = f"v{k}"
    return src[:m.start(1)] + "\n".join(prolog + lines) + src[m.end(1):]


def split(src, pieces):
    """The unit with casadi_f0's body cut into ``pieces`` functions; the values live across a cut go through
    an array (CasADi's slots ``aNNNN`` reuse names, so liveness is computed on the statements)."""
    m = _body(src)
    body = m.group(1).split("\n")
    prolog = [ln for ln in body if ln.startswith(("  casadi_real symkin_", "  symkin_x[", "  symkin_sincos("))]
    stmts = [ln for ln in body if not ln.startswith("  casadi_real a") and ln not in prolog]
    var = re.compile(r"\ba(\d+)\b")
    size = -(-len(stmts) // pieces)
    parts = [stmts[i:i + size] for i in range(0, len(stmts), size)]
    written, live_in, live_out = liveness(parts)
    width = len(var.findall(" ".join(ln for ln in body if ln.startswith("  casadi_real a"))))
    ins = sorted({int(a) for a in re.findall(r"arg\[(\d+)\]", "\n".join(stmts))})
    outs = sorted({int(o) for o in re.findall(r"res\[(\d+)\]", "\n".join(stmts))})
    params = ", ".join([f"const casadi_real* restrict x{a}" for a in ins] + [f"casadi_real* restrict r{o}" for o in outs]
                       + ["const casadi_real* restrict symkin_sin", "const casadi_real* restrict symkin_cos",
                          "casadi_real* restrict w"])
    call = ", ".join([f"arg[{a}]" for a in ins] + [f"res[{o}]" for o in outs] + ["symkin_sin", "symkin_cos", "w"])
    functions = []
    for i, p in enumerate(parts):
        used = sorted({int(v) for ln in p for v in var.findall(ln)} | live_in[i])
        text = [f"static __attribute__((noinline)) void casadi_part{i}({params}) {{"]
        text += ["  casadi_real " + ", ".join(f"a{v:04d}" for v in used) + ";"] if used else []
        text += [f"  a{v:04d}=w[{v}];" for v in sorted(live_in[i])]
        for ln in p:
            ln = re.sub(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0", r"x\1[\2]", ln)
            text.append(re.sub(r"if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]", r"r\1[\2]", ln))
        text += [f"  w[{v}]=a{v:04d};" for v in sorted(live_out[i] & written[i])] + ["}"]
        functions.append("\n".join(text))
    guard = " || ".join([f"!res[{o}]" for o in outs] + [f"!arg[{a}]" for a in ins])
    if "symkin_sin" not in "\n".join(prolog):
        prolog = ["  casadi_real symkin_sin[1], symkin_cos[1];"]
    entry = "\n".join(["SYMKIN_LARGE static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
                       "casadi_real* w0, int mem) {", f"  casadi_real w[{width}];"] + prolog
                      + [f"  if ({guard}) return 1;"] + [f"  casadi_part{i}({call});" for i in range(len(parts))]
                      + ["  return 0;", "}"])
    return src[:m.start()] + "\n\n".join(functions) + "\n\n" + entry + src[m.end():]


def nonull(src):
    """The unit with casadi_f0's tests of its pointers left out (``arg[i]? arg[i][k] : 0`` -> ``x_i[k]``,
    ``if (res[o]!=0) res[o][k]=`` -> ``r_o[k]=``, ``restrict`` locals read once), one function."""
    m = _body(src)
    body = m.group(1)
    ins = sorted({int(a) for a in re.findall(r"arg\[(\d+)\]", body)})
    outs = sorted({int(o) for o in re.findall(r"res\[(\d+)\]", body)})
    head = [f"  const casadi_real* restrict x{a}=arg[{a}];" for a in ins] + [f"  casadi_real* restrict r{o}=res[{o}];" for o in outs]
    body = re.sub(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0", r"x\1[\2]", body)
    body = re.sub(r"if \(res\[(\d+)\]!=0\) res\[\1\]\[(\d+)\]", r"r\1[\2]", body)
    lines = body.split("\n")
    decl = [ln for ln in lines if ln.startswith("  casadi_real a")]
    return src[:m.start(1)] + "\n".join(decl + head + [ln for ln in lines if ln not in decl]) + src[m.end(1):]


def compile_unit(cc, flags, source, obj):
    """Compile ``source``; the CPU seconds the compiler took."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([cc, *flags, "-fPIC", "-c", str(source), "-o", str(obj)], check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def stack_profile(obj):
    """(stack frame bytes of the largest function, instructions addressing the stack, all instructions)."""
    text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(obj)], capture_output=True, text=True,
                          check=True).stdout
    frames = [int(x, 16) for x in re.findall(r"sub\s+\$0x([0-9a-f]+),%rsp", text) if int(x, 16) < 1 << 63]   # not $-128
    insns = [ln for ln in text.split("\n") if re.match(r"\s+[0-9a-f]+:\s", ln)]
    return max(frames, default=0), sum("(%rsp)" in ln for ln in insns), len(insns)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--export", type=Path, required=True, help="an export folder (bench_codegen.py --c-only keeps one)")
    p.add_argument("--function", default="rnea_derivatives", help="a large function of that export")
    p.add_argument("--harness", type=Path, default=None, help="the Pinocchio harness (bench_codegen.py builds it)")
    p.add_argument("--variants", default="og,pieces,o1_strict,o1_nodom,scheduled,split")
    p.add_argument("--pieces", type=int, default=8, help="split: the number of functions")
    p.add_argument("--statements", type=int, default=None,
                   help="pieces: the statements of one piece (default symkin.codegen.pieces.STATEMENTS)")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--iterations", type=int, default=10000)
    p.add_argument("--cc", default="gcc")
    a = p.parse_args()
    out = a.export
    name = next(out.glob("*.h")).stem
    key = a.function
    unit = out / f"{name}_{key}.c"
    if not unit.exists():
        raise SystemExit(f"{unit} does not exist: {key} is not a large unit of this export")
    objects = re.search(r"^OBJECTS = (.*)$", (out / "Makefile").read_text(), re.M).group(1).split()
    units = [o for o in objects if o != f"{name}_batch.o"]                  # NAME.o and the large units
    subprocess.run(["make", "-s", "-C", str(out), *units], check=True)
    f = ca.Function.load(str(out / f"{name}_{key}.casadi"))
    nq = max(f.size1_in(i) for i in range(f.n_in()))
    nout = sum(f.numel_out(i) for i in range(f.n_out()))
    offsets = [sum(f.numel_out(j) for j in range(i)) for i in range(f.n_out())]
    args = [f"in_[{i}] + ((k) % POOL) * {nq}" for i in range(f.n_in())] + [f"out_ + {o}" for o in offsets]
    work = out / "large_unit_study"
    work.mkdir(exist_ok=True)
    main_c = work / "main.c"
    main_c.write_text(MAIN.replace("@NAME@", name).replace("@KEY@", key).replace("@NIN@", str(f.n_in()))
                      .replace("@NQ@", str(nq)).replace("@NOUT@", str(nout)).replace("@ARGS@", ", ".join(args)))
    src = unit.read_text()
    others = [out / o for o in units if o not in (f"{name}.o", f"{name}_{key}.o")]
    base = ["-O3", "-Wall", "-Wextra", f"-I{out}"]
    variants = {
        "og": (src, ["-O3"]),
        "o1_strict": (src, ["-O1", "-fstrict-aliasing", "-DSYMKIN_LARGE_O3"]),
        "o1_nodom": (src, ["-O1", "-fstrict-aliasing", "-fno-tree-dominator-opts", "-DSYMKIN_LARGE_O3"]),
        "scheduled": (lambda: scheduled(src, f), ["-O3"]),
        "split": (lambda: split(src, a.pieces), ["-O1", "-fstrict-aliasing", "-DSYMKIN_LARGE_O3"]),
        "split_o2": (lambda: split(src, a.pieces), ["-O2", "-DSYMKIN_LARGE_O3"]),
        "nonull_og": (lambda: nonull(src), ["-O3"]),
        "nonull_o2": (lambda: nonull(src), ["-O2", "-DSYMKIN_LARGE_O3"]),
        "pieces": (lambda: pieces.split(src, a.statements), ["-O3"]),
        "pieces_o2": (lambda: pieces.split(src, a.statements), ["-O2", "-DSYMKIN_LARGE_O3"]),
        "og_avx2": (src, ["-O3", "-mavx2"]),
        "og_avx2fma": (src, ["-O3", "-mavx2", "-mfma"]),
        "og_avx512": (src, ["-O3", "-mavx2", "-mavx512f", "-mavx512vl", "-mavx512dq"]),
        "o2_avx2fma": (src, ["-O2", "-mavx2", "-mfma", "-DSYMKIN_LARGE_O3"]),
        "o1_avx2fma": (src, ["-O1", "-mavx2", "-mfma", "-DSYMKIN_LARGE_O3"]),
        "o2_avx2": (src, ["-O2", "-mavx2", "-DSYMKIN_LARGE_O3"]),
    }
    built = {}
    for v in a.variants.split(","):
        text, flags = variants[v]
        text = text() if callable(text) else text
        c_file, obj = work / f"{v}.c", work / f"{v}.o"
        c_file.write_text(text)
        cpu = compile_unit(a.cc, flags, c_file, obj)
        frame, stack, insns = stack_profile(obj)
        binary = work / f"bench_{v}"
        subprocess.run([a.cc, *base, "-o", str(binary), str(main_c), str(out / f"{name}.o"), str(obj),
                        *map(str, others), "-lm", "-pthread"], check=True)
        built[v] = binary
        print(f"{v:<10} compile {cpu:6.1f} CPU-s   frame {frame:6d} B   {stack:6d} of {insns:6d} instructions "
              f"address the stack", flush=True)
    reference = subprocess.run([str(built[next(iter(built))]), "1", "check"], capture_output=True, text=True,
                               check=True).stdout.split()
    scale = max(abs(float(x)) for x in reference)
    for v, binary in built.items():
        got = subprocess.run([str(binary), "1", "check"], capture_output=True, text=True, check=True).stdout.split()
        worst = max(abs(float(x) - float(y)) for x, y in zip(got, reference))
        print(f"{v:<10} outputs of 3 states vs {next(iter(built))}: max |difference| {worst:.1e} "
              f"(largest entry {scale:.1e})")
        if worst > 1e-9 * scale:
            raise SystemExit(f"{v} computes other numbers")
    times = {v: [] for v in built}
    ref = []
    for _ in range(a.rounds):                        # alternate the programs: a shared machine's load moves
        for v, binary in built.items():
            times[v].append(float(subprocess.run([str(binary), str(a.iterations)], capture_output=True, text=True,
                                                 check=True).stdout))
        if a.harness:
            lines = subprocess.run([str(a.harness), str(out / "pinocchio_model.txt"), str(a.iterations)],
                                   capture_output=True, text=True, check=True).stdout.split("\n")
            ref.append(next(float(ln.split()[1]) for ln in lines if ln.startswith(PINOCCHIO[key] + " ")))
    print(f"\n{name} {key}: ns per call, best of {a.rounds} runs (range)"
          + (f"; Pinocchio {PINOCCHIO[key]} {min(ref):.0f} ({min(ref):.0f}-{max(ref):.0f})" if ref else ""))
    for v, t in times.items():
        ratio = f"   / Pinocchio {min(t) / min(ref):.2f}" if ref else ""
        print(f"{v:<10} {min(t):9.0f} ({min(t):.0f}-{max(t):.0f})   / og {min(t) / min(times['og']) if 'og' in times else 1:.3f}"
              f"{ratio}")


if __name__ == "__main__":
    main()
