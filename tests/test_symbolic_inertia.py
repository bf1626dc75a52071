"""``--symbolic-inertia`` / ``symbolic_inertia=True`` (issue 28): every link's mass, centre of mass and
inertia as symbols valued as the spec, so that substituting the values gives the numeric model back."""
from __future__ import annotations

import numpy as np
import sympy as sp

import symkin
from helpers import run


def test_puma560_symbolic_M_equals_the_numeric_one():
    numeric = symkin.load("puma560")
    robot = symkin.load("puma560", symbolic_inertia=True)
    names = {s.name for s in robot.parameters}
    assert {"m2", "cx2", "cy2", "cz2", "Ixx2", "Iyy2", "Izz2", "Ixy2", "Ixz2", "Iyz2"} <= names
    M = robot.mass_matrix()                      # SymPy, in the inertial symbols
    assert {"m6", "Izz6", "cx6"} <= {s.name for s in M.free_symbols}
    values = robot.parameter_values
    # cse: the recursive M shares its subtrees; printed once each, not at every occurrence (1.4 -> 0.25 s)
    f = sp.lambdify([list(robot.q)] + list(values), M, "numpy", cse=True)
    Mn = numeric.function("M")                   # CasADi, the spec's numbers from the start
    rng = np.random.default_rng(28)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        a = np.array(f(q, *[float(v) for v in values.values()]), dtype=float)
        b = np.array(Mn(q))
        assert np.allclose(a, b, rtol=0, atol=1e-12), np.abs(a - b).max()
    # and the compiled function of the symbolic robot uses the values too
    assert np.allclose(np.array(robot.function("M")(q)), b, atol=1e-12)


def test_names_values_and_what_stays(capsys):
    base = symkin.load("planar2r")
    r = base.with_symbolic_inertia()
    p = r.symbols
    assert r.joints[0].link.mass is p["m1"]                 # the spec's own m1 is kept
    assert r.parameters[p["cx1"]] == -0.5 and r.parameters[p["Izz2"]] == 0.0427
    assert "lc1" not in p and "I1" not in p                 # only the replaced inertials used them
    assert "a1" in p
    rc, out, _ = run(capsys, "derive", "planar2r", "--symbolic-inertia", "--section", "M", "--quiet")
    assert rc == 0 and "M_22 = Izz_2 + a_2² m_2 + 2 a_2 cx_2 m_2 + cx_2² m_2 + cy_2² m_2" in out
    rc, out, _ = run(capsys, "derive", "planar2r", "--symbolic-inertia", "--numeric", "--section", "M", "--quiet")
    rc, ref, _ = run(capsys, "derive", "planar2r", "--numeric", "--section", "M", "--quiet")
    assert out.split("Dynamics")[1] == ref.split("Dynamics")[1]


def test_christoffel_derivatives_of_the_printed_forms():
    """The Christoffel symbols of an ungrouped M differentiate its printed forms term by term
    (``Form.derivative``): equal to ``sympy.diff`` of the printed entry at random values (seeded,
    1e-12), for every entry and joint of a 3R arm with symbolic inertias."""
    from symkin.report import dynamic_sections as ds
    from symkin.report.derivation import Derivation, Options
    r = symkin.load("planar3r").with_symbolic_inertia()
    d = Derivation(r, Options())
    M, forms = ds._M(d), d.forms("M")
    assert d.constants is None                                   # printed as its forms, not grouped
    rng = np.random.default_rng(28)
    symbols = sorted(set().union(*(M[i, j].free_symbols for i in range(3) for j in range(3))), key=str)
    for _ in range(2):
        values = {s: sp.Float(rng.uniform(-1.5, 1.5)) for s in symbols}
        for a in range(3):
            for b in range(3):
                for k, qk in enumerate(r.q):
                    mine = forms[a][b].derivative(k, qk)
                    assert mine is not None
                    assert abs(float((mine - sp.diff(M[a, b], qk)).xreplace(values))) < 1e-12


def test_christoffel_derivatives_of_the_grouped_print():
    """When M prints in named constants (``K_1 + K_2 c_2² + ...``: numeric inertials, or
    ``group_constants``), the Christoffel symbols differentiate that print monomial by monomial
    (``Form.grouped_derivative``): equal to ``sympy.diff`` of the printed entry at random values of q,
    the parameters and the constants (seeded, 1e-12), for every entry and joint of a 3R arm and the SCARA."""
    from symkin.report import dynamic_sections as ds
    from symkin.report.derivation import Derivation, Options
    rng = np.random.default_rng(29)
    for r in (symkin.load("planar3r"), symkin.load("scara")):
        d = Derivation(r, Options(group_constants=True))
        M, forms = ds._M(d), d.forms("M")
        assert d.constants is not None and d.constants.used()                              # printed in named constants
        symbols = sorted(set().union(*(M[i, j].free_symbols for i in range(r.n) for j in range(r.n))), key=str)
        values = {s: sp.Float(rng.uniform(-1.5, 1.5)) for s in symbols}
        nonzero = 0
        for a in range(r.n):
            for b in range(r.n):
                if forms[a][b].grouped is None:                      # a constant entry: SymPy's diff
                    assert not M[a, b].free_symbols
                    continue
                for k, qk in enumerate(r.q):
                    mine = forms[a][b].grouped_derivative(k, qk)
                    assert mine is not None
                    ref = sp.diff(M[a, b], qk)
                    nonzero += ref != 0
                    assert abs(float((mine - ref).xreplace(values))) < 1e-12
        assert nonzero > 0
