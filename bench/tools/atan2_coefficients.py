"""The coefficients of the exported ik_all's atan2 (templates/ik_all.c.j2, ``ik_all_atan2_``).

atan(u) = u + u z P(z), z = u^2, for |u| <= tan(pi/8): P interpolates (atan(u)/u - 1)/z at the
Chebyshev nodes of [0, tan(pi/8)^2], degree 10, in 50-digit arithmetic (mpmath), then rounded to
doubles. Prints the coefficients (constant term first) and the worst relative error of the
double evaluation against mpmath over 20,000 seeded random u.

    python bench/tools/atan2_coefficients.py
"""
import random

import mpmath as mp

DEGREE = 10


def coefficients(degree=DEGREE):
    mp.mp.dps = 50
    zmax = mp.tan(mp.pi / 8) ** 2

    def f(z):
        s = mp.sqrt(z)
        return (mp.atan(s) / s - 1) / z
    n = degree + 1
    nodes = [zmax / 2 * (1 - mp.cos(mp.pi * (k + mp.mpf(1) / 2) / n)) for k in range(n)]
    A = mp.matrix([[x ** j for j in range(n)] for x in nodes])
    c = mp.lu_solve(A, mp.matrix([f(x) for x in nodes]))
    return [float(c[j]) for j in range(n)]


def worst_error(c, samples=20000, seed=1):
    rng = random.Random(seed)
    worst = 0.0
    for _ in range(samples):
        u = rng.uniform(1e-8, float(mp.tan(mp.pi / 8)))
        z = u * u
        p = c[-1]
        for a in reversed(c[:-1]):
            p = p * z + a
        ref = mp.atan(mp.mpf(u))
        worst = max(worst, float(abs((mp.mpf(u + u * z * p) - ref) / ref)))
    return worst


if __name__ == "__main__":
    c = coefficients()
    print(", ".join(repr(x) for x in c))
    print(f"worst relative error {worst_error(c):.3g}")
