"""The joint angles' sines and cosines of CasADi's C, computed in one vectorised pass.

CasADi's straight-line C takes ``sin`` and ``cos`` of each joint angle where the algorithm first needs
them, one libm call at a time (talos's ``M``: 30 angles, about a fifth of its time). :func:`hoist_trig`
rewrites each function's body: every ``aX=sin(aY);`` / ``aX=cos(aY);`` whose argument ``aY`` holds an
input entry as loaded (``aY=arg[k]? arg[k][i] : 0;``) reads ``symkin_sin[j]`` / ``symkin_cos[j]``
instead, and the function starts by computing all of them with :data:`SINCOS_C`'s ``symkin_sincos``:
glibc's vector sine and cosine (libmvec: four lanes on a CPU with AVX2, chosen at run time, else two;
within 2 ulp of libm's; ``-lm`` links it as needed) on x86-64 with glibc 2.22 or later (libmvec's first release) and GCC or Clang (``-DSYMKIN_SINCOS_NO_AVX2``: two lanes always), libm's ``sin``/``cos`` elsewhere or with ``-DSYMKIN_NO_LIBMVEC``.
A sine of anything else (a sum of angles) stays as CasADi wrote it.
"""
from __future__ import annotations

import re

#: the helper the rewritten functions call (written once per translation unit that needs it)
SINCOS_C = r"""
/* the joint angles' sin and cos, computed in one pass before the straight-line code (symkin) */
#if defined(__x86_64__) && defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 22)) && defined(__GNUC__) && !defined(SYMKIN_NO_LIBMVEC)
/* glibc's libmvec (the x86-64 vector function ABI): four lanes with AVX2 (chosen when the CPU has it), else two.
 * GCC's vector types are __m256d / __m128d themselves; <immintrin.h> is not included (parsing it costs more
 * than compiling a small export, and the batch kernels define its builtins themselves in one unit) */
typedef double symkin_v4d __attribute__((__vector_size__(32)));
typedef double symkin_v2d __attribute__((__vector_size__(16)));
/* the AVX2 ones declared for AVX2 too: Clang refuses a call passing a 32-byte vector to a function declared
 * without AVX ("changes the ABI"), even from an AVX2 function */
__attribute__((target("avx2"))) symkin_v4d _ZGVdN4v_sin(symkin_v4d x);
__attribute__((target("avx2"))) symkin_v4d _ZGVdN4v_cos(symkin_v4d x);
symkin_v2d _ZGVbN2v_sin(symkin_v2d x);
symkin_v2d _ZGVbN2v_cos(symkin_v2d x);
#ifndef SYMKIN_SINCOS_NO_AVX2
__attribute__((target("avx2"))) static void symkin_sincos4(int n, const casadi_real* x, casadi_real* s, casadi_real* c) {
  int i, j;
  for (i = 0; i < n; i += 4) {
    symkin_v4d v = {0., 0., 0., 0.}, sv, cv;
    for (j = 0; j < 4 && i + j < n; ++j) v[j] = x[i + j];
    sv = _ZGVdN4v_sin(v);
    cv = _ZGVdN4v_cos(v);
    for (j = 0; j < 4 && i + j < n; ++j) { s[i + j] = sv[j]; c[i + j] = cv[j]; }
  }
}
#endif
static void symkin_sincos(int n, const casadi_real* x, casadi_real* s, casadi_real* c) {
  int i;
#ifndef SYMKIN_SINCOS_NO_AVX2
  if (__builtin_cpu_supports("avx2")) { symkin_sincos4(n, x, s, c); return; }
#endif
  for (i = 0; i < n; i += 2) {
    symkin_v2d v = {x[i], i + 1 < n ? x[i + 1] : 0.}, sv, cv;
    sv = _ZGVbN2v_sin(v);
    cv = _ZGVbN2v_cos(v);
    s[i] = sv[0]; c[i] = cv[0];
    if (i + 1 < n) { s[i + 1] = sv[1]; c[i + 1] = cv[1]; }
  }
}
#else
static void symkin_sincos(int n, const casadi_real* x, casadi_real* s, casadi_real* c) {
  int i;
  for (i = 0; i < n; ++i) { s[i] = sin(x[i]); c[i] = cos(x[i]); }
}
#endif
"""

_HEAD = re.compile(r"(?:SYMKIN_LARGE |SYMKIN_UNIT )?(?:static )?int (\w+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
                   r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n")
_LOAD = re.compile(r"  (a\w+)=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;")
_TRIG = re.compile(r"  (a\w+)=(sin|cos)\((a\w+)\);")
_ASSIGN = re.compile(r"  (a\w+)=")


def _rewrite_body(body: str) -> tuple[str, int]:
    """One function's body (after its opening brace) rewritten; the number of angles hoisted."""
    lines = body.split("\n")
    loaded: dict[str, tuple[str, str]] = {}   # work variable -> (input, entry) it holds
    angles: dict[tuple[str, str], int] = {}   # (input, entry) -> its index in symkin_sin / symkin_cos
    out = []
    for line in lines:
        m = _TRIG.fullmatch(line)
        if m and m.group(3) in loaded:
            j = angles.setdefault(loaded[m.group(3)], len(angles))
            out.append(f"  {m.group(1)}=symkin_{m.group(2)}[{j}];")
            loaded.pop(m.group(1), None)
            continue
        m = _LOAD.fullmatch(line)
        if m:
            loaded[m.group(1)] = (m.group(2), m.group(3))
        else:
            a = _ASSIGN.match(line)
            if a:
                loaded.pop(a.group(1), None)
            elif line.strip() and not line.startswith(("  casadi_real ", "  if (res[", "  return 0;")):
                return body, 0   # a statement of a form not followed here: this function stays as it is
        out.append(line)
    if not angles:
        return body, 0
    n = len(angles)
    decl = 0
    while decl < len(out) and out[decl].startswith("  casadi_real "):
        decl += 1
    prologue = [f"  casadi_real symkin_x[{n}], symkin_sin[{n}], symkin_cos[{n}];"]
    prologue += [f"  symkin_x[{j}]=arg[{k}]? arg[{k}][{i}] : 0;" for (k, i), j in angles.items()]
    prologue.append(f"  symkin_sincos({n}, symkin_x, symkin_sin, symkin_cos);")
    return "\n".join(out[:decl] + prologue + out[decl:]), n


def hoist_trig(text: str) -> tuple[str, int]:
    """CasADi's C ``text`` with every function's joint-angle sines and cosines computed in one pass by
    ``symkin_sincos`` (its definition, :data:`SINCOS_C`, inserted before the first function); and the
    number of angles hoisted over all functions (0: ``text`` unchanged)."""
    out, at, total, first = [], 0, 0, None
    for head in _HEAD.finditer(text):
        if head.start() < at:
            continue
        end = text.find("\n}\n", head.end())
        if end < 0:
            break
        if first is None:
            first = head.start()
            comment = text.rfind("\n/*", 0, first)   # the function's comment line stays next to it
            if comment >= 0 and text.find("\n", comment + 1) == first - 1:
                first = comment + 1
        body, n = _rewrite_body(text[head.end():end])
        out.append(text[at:head.end()] + body)
        at = end
        total += n
    if not total:
        return text, 0
    out.append(text[at:])
    text = "".join(out)
    return text[:first] + SINCOS_C.lstrip("\n") + "\n" + text[first:], total
