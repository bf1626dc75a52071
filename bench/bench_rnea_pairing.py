"""The RNEA derivatives' pairing step in a C loop, measured against CasADi's straight-line code (a design study).

``rnea_derivatives`` (:func:`symkin.dynamics.derivatives.rnea_derivatives`) is a forward and a backward pass
(:func:`~symkin.dynamics.derivatives.rnea_passes`: per-body 6-vectors) and a pairing of them
(:func:`~symkin.dynamics.derivatives.pair`: ``Dq[i][k] = S_i . Fq_k``, ... for every body ``i`` and ``k`` in its
subtree). In the body order of symkin's trees a subtree is a contiguous range, so with the per-body vectors
stored component-major (6 rows x nb) the pairing for one ``i`` is a few dot products over a contiguous range of
``k``, a loop GCC vectorises (AVX2 + FMA here). This script builds, for one robot:

* ``mono``: the exported ``rnea_derivatives`` (CasADi's C of the whole function, dense row-major outputs);
* ``parts``: CasADi's C of the passes, of the pairing of the bodies *not* in ``--rows`` (``one``: the bodies of
  multi-DoF joints, whose motion subspaces are constant unit axes that fold away in SX; ``all``: none) and the
  diagonal friction / armature terms, followed by a C loop pairing the bodies of ``--rows``;

compiles both as the export would (``-O3``; a function over 30,000 SX instructions at ``-Og``, the structural
zeros' stores left out and the outputs cleared by ``memset``), checks that they agree, and times them in
alternating short windows over 64 seeded states (best window of each; the ratio is what to read on a loaded
machine). Results are in bench/README.md ("RNEA derivatives: the pairing in a C loop").

    python bench/bench_rnea_pairing.py --robot talos --rows all
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from bench_codegen import load_robot   # noqa: E402

LARGE = 30_000

MAIN = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#define N @N@
#define NQ @NQ@
#define NB @NB@
#define NR @NR@
int mono(const double **, double **, long long *, double *, int);
int parts(const double **, double **, long long *, double *, int);
static const int rows_[NR] = { @ROWS@ };
static const int ends_[NR] = { @ENDS@ };   /* one past the subtree of each row body */
static const int same_[NR] = { @SAME@ };   /* one past the bodies of its multi-DoF joint (Fq0 there) */
static inline __attribute__((always_inline)) void pair_body(const double *C, const double *R, double *Dq, double *Dv,
                                                            double *M) {
  double tq[NB], tv[NB];
  int j, k, r;
  for (j = 0; j < NR; ++j) {
    const int i = rows_[j], e = ends_[j];
    const double *s = R + 24 * j, *aq = s + 6, *vq = s + 12, *av = s + 18;
    double *dq = Dq + i * N, *dv = Dv + i * N, *m = M + i * N;
    for (k = i; k < same_[j]; ++k) {
      double a = 0;
      for (r = 0; r < 6; ++r) a += s[r] * C[(24 + r) * NB + k];
      dq[k] += a;
    }
    for (k = same_[j] > i ? same_[j] : i; k < e; ++k) {
      double a = 0;
      for (r = 0; r < 6; ++r) a += s[r] * C[r * NB + k];
      dq[k] += a;
    }
    for (k = i; k < e; ++k) {
      double b = 0, c = 0, x = 0, y = 0;
      for (r = 0; r < 6; ++r) {
        const double fv = C[(6 + r) * NB + k], fa = C[(12 + r) * NB + k], ft = C[(18 + r) * NB + k];
        b += s[r] * fv; c += s[r] * fa;
        x += fa * aq[r] + ft * vq[r]; y += fa * av[r] + ft * s[r];
      }
      dv[k] += b; m[k] += c; tq[k] = x; tv[k] = y;
    }
    for (k = i + 1; k < e; ++k) { Dq[k * N + i] += tq[k]; Dv[k * N + i] += tv[k]; M[k * N + i] = m[k]; }
  }
}
__attribute__((target("avx2,fma"))) static void pair_avx2(const double *C, const double *R, double *Dq, double *Dv,
                                                          double *M) { pair_body(C, R, Dq, Dv, M); }
static void pair_(const double *C, const double *R, double *Dq, double *Dv, double *M) {
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) { pair_avx2(C, R, Dq, Dv, M); return; }
  pair_body(C, R, Dq, Dv, M);
}
static long long iw[1]; static double w[1];
static double cv[30 * NB], rv[24 * NR + 1];
static void run_parts(const double *q, const double *qd, const double *qdd, double *dq, double *dv, double *M) {
  const double *arg[3] = {q, qd, qdd}; double *res[5] = {dq, dv, M, cv, rv};
  memset(dq, 0, sizeof(double) * N * N); memset(dv, 0, sizeof(double) * N * N); memset(M, 0, sizeof(double) * N * N);
  parts(arg, res, iw, w, 0);
  pair_(cv, rv, dq, dv, M);
}
static void run_mono(const double *q, const double *qd, const double *qdd, double *dq, double *dv, double *M) {
  const double *arg[3] = {q, qd, qdd}; double *res[3] = {dq, dv, M};
  memset(dq, 0, sizeof(double) * N * N); memset(dv, 0, sizeof(double) * N * N); memset(M, 0, sizeof(double) * N * N);
  mono(arg, res, iw, w, 0);
}
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
#define S 64
static double q[S][NQ], qd[S][N], qdd[S][N], o1[3 * N * N], o2[3 * N * N];
int main(void) {
  int s, i, rep, it;
  double err = 0, scale = 0, b1 = 1e9, b2 = 1e9;
  srand(25);
  for (s = 0; s < S; ++s) {
    for (i = 0; i < NQ; ++i) q[s][i] = 2.0 * rand() / RAND_MAX - 1;
    for (i = 0; i < N; ++i) { qd[s][i] = 2.0 * rand() / RAND_MAX - 1; qdd[s][i] = 2.0 * rand() / RAND_MAX - 1; }
  }
  for (s = 0; s < S; ++s) {
    run_mono(q[s], qd[s], qdd[s], o1, o1 + N * N, o1 + 2 * N * N);
    run_parts(q[s], qd[s], qdd[s], o2, o2 + N * N, o2 + 2 * N * N);
    for (i = 0; i < 3 * N * N; ++i) {
      if (fabs(o1[i] - o2[i]) > err) err = fabs(o1[i] - o2[i]);
      if (fabs(o1[i]) > scale) scale = fabs(o1[i]);
    }
  }
  printf("largest difference %.3g (largest entry %.3g)\n", err, scale);
  for (rep = 0; rep < 400; ++rep) {
    double t0 = now(), t1, t2;
    for (it = 0; it < 5; ++it) for (s = 0; s < S; ++s) run_mono(q[s], qd[s], qdd[s], o1, o1 + N * N, o1 + 2 * N * N);
    t1 = now();
    for (it = 0; it < 5; ++it) for (s = 0; s < S; ++s) run_parts(q[s], qd[s], qdd[s], o2, o2 + N * N, o2 + 2 * N * N);
    t2 = now();
    if (t1 - t0 < b1) b1 = t1 - t0;
    if (t2 - t1 < b2) b2 = t2 - t1;
  }
  printf("CasADi's rnea_derivatives %.2f us; passes + pairing loop %.2f us; ratio %.3f\n",
         b1 / (5 * S) * 1e6, b2 / (5 * S) * 1e6, b2 / b1);
  return err > 1e-9 * (1 + scale);
}
"""


def _six(x):
    return [0] * 6 if x is None else [x[0][k, 0] for k in range(3)] + [x[1][k, 0] for k in range(3)]


def parts_function(robot, rows):
    """``(q, qd, qdd) -> (Dq, Dv, M without the pairing of rows, the column vectors, the row vectors)``."""
    from symkin.dynamics.derivative_builders import _mat, _plus_diagonal, _split, terms, viscous
    from symkin.dynamics.derivatives import pair, rnea_passes
    T = terms(robot)
    tree, nb = T.tree, T.tree.nb
    P = rnea_passes(tree, T.F.q, T.F.qd, _split(T.s.qdd, T.n), world=T.world)
    dq, dv, M = pair(tree, P, rows=[i for i in range(nb) if i not in set(rows)])
    dv = _plus_diagonal(dv, viscous(tree.chain), T.E)
    M = _plus_diagonal(M, T.armature, T.E)
    cols = [[_six(x[k])[r] for k in range(nb)] for x in (P.Fq, P.Fv, P.Fa, P.Ft, P.Fq0) for r in range(6)]
    heads = [[_six(x[i])[r] for i in rows] for x in (P.S, P.dAdq, P.dVdq, P.dAdv) for r in range(6)] or [[0]]
    names, args = T.s.inputs("q", "qd", "qdd")
    outs = [ca.densify(_mat(dq).T), ca.densify(_mat(dv).T), ca.densify(_mat(M).T), ca.densify(_mat(cols).T),
            ca.densify(_mat(heads))]
    return ca.Function("parts", args, ca.cse(outs))


def c_text(f, name):
    """CasADi's C of ``f`` as the export compiles it: -Og over the large-function mark, no stores of zeros."""
    cg = ca.CodeGenerator(f"{name}.c", {"casadi_real": "double", "casadi_int": "long long int", "with_header": False})
    cg.add(f)
    text = cg.dump()
    if f.n_instructions() > LARGE:
        text = re.sub(r"^static int casadi_f0\(", '__attribute__((optimize("Og"))) static int casadi_f0(', text,
                      count=1, flags=re.M)
    zeros = set(re.findall(r"^  (a\d+)=0\.;$", text, re.M))
    keep = [line for line in text.split("\n")
            if not ((m := re.fullmatch(r"  if \(res\[\d+\]!=0\) res\[\d+\]\[\d+\]=(a\d+);", line)) and m.group(1) in zeros)]
    return "\n".join(keep)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--robot", default="talos", help="a bench_codegen.py robot (talos, solo12, ...)")
    p.add_argument("--rows", choices=["all", "one"], default="all",
                   help="the bodies paired in the C loop: all, or those of 1-DoF joints")
    a = p.parse_args()
    from symkin.dynamics.derivative_builders import terms
    from symkin.dynamics.derivatives import joint_heads, joint_width, subtree_lists
    robot, _ = load_robot(a.robot)
    f = robot.function("rnea_derivatives", friction=True)
    x = f.sx_in()
    mono = ca.Function("mono", x, [ca.densify(o.T) for o in f(*x)])
    tree = terms(robot).tree
    if tree.chain.mimic:
        raise SystemExit("mimic joints: the loop form does not cover them")
    nb = tree.nb
    rows = list(range(nb)) if a.rows == "all" else [i for i, b in enumerate(tree.bodies) if b.multi is None]
    subs = subtree_lists(tree)
    assert all(s == list(range(i, i + len(s))) for i, s in enumerate(subs)), "subtrees are not contiguous"
    head = joint_heads(tree)
    same = [head[i] + joint_width(tree, head[i]) if tree.bodies[i].multi is not None else i for i in rows]
    part = parts_function(robot, rows)
    print(f"{robot.name}: SX instructions {mono.n_instructions()} (rnea_derivatives) vs {part.n_instructions()} "
          f"(passes and the other pairings) + a loop over {sum(len(subs[i]) for i in rows)} pairs (rows: {a.rows})")
    fill = {"@N@": robot.n, "@NQ@": robot.nq, "@NB@": nb, "@NR@": len(rows), "@ROWS@": ", ".join(map(str, rows)),
            "@ENDS@": ", ".join(str(i + len(subs[i])) for i in rows), "@SAME@": ", ".join(map(str, same))}
    src = MAIN
    for k, v in fill.items():
        src = src.replace(k, str(v))
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "mono.c").write_text(c_text(mono, "mono"))
        (d / "parts.c").write_text(c_text(part, "parts"))
        (d / "main.c").write_text(src)
        for u in ("mono", "parts", "main"):
            subprocess.run(["cc", "-O3", "-c", f"{u}.c"], cwd=d, check=True)
        subprocess.run(["cc", "-O3", "-o", "main", "main.o", "mono.o", "parts.o", "-lm"], cwd=d, check=True)
        for _ in range(3):
            out = subprocess.run([str(d / "main")], capture_output=True, text=True)
            print(out.stdout.strip())
            if out.returncode:
                raise SystemExit("the two disagree")


if __name__ == "__main__":
    main()
