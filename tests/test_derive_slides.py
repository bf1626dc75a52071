"""``symkin derive`` for slides (issue 28): ``--no-friction``, ``C q̇`` by default and the Christoffel
symbols behind ``--christoffel``, ``--format latex --body-only``, several ``--section`` s and
``--element M_11``."""
from __future__ import annotations

import json
import re

import sympy as sp

import symkin
from helpers import one_error, run
from symkin.report.derivation import Options, derive

FRICTION = """
name: rubbing_link
convention: dh
parameters: {l: 0.5, m: 2.0, B: 0.1, Fc: 0.3}
gravity: [0, -9.81, 0]
joints:
  - name: q
    type: revolute
    a: l
    alpha: 0
    d: 0
    theta: 0
    link: {mass: m, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}
    friction: {viscous: B, coulomb: Fc}
"""


def test_no_friction(capsys, tmp_path):
    spec = tmp_path / "rubbing.yaml"
    spec.write_text(FRICTION)
    rc, out, _ = run(capsys, "derive", str(spec), "--dynamics", "--quiet")
    assert rc == 0 and "τ_f(q̇) = " in out and re.search(r"^τ_1 = .*B q̇_1", out, re.M)
    rc, out, _ = run(capsys, "derive", str(spec), "--dynamics", "--no-friction", "--quiet")
    assert rc == 0 and "τ_f" not in out and "B q̇_1" not in out and "sign" not in out
    assert re.search(r"^τ_1 = l² m q̈_1 \+ 9.81 l m c_1$", out, re.M), out
    # the worked solution too
    rc, out, _ = run(capsys, "derive", str(spec), "--steps", "--no-friction", "--quiet")
    assert rc == 0 and "friction" not in out and "B q̇" not in out


def test_C_qd_by_default_christoffel_on_request(capsys):
    """planar2r's C fits the line and prints whole; the Christoffel symbols only with --christoffel;
    C q̇ joint by joint for an arm whose C does not fit (the Stanford arm)."""
    rc, out, _ = run(capsys, "derive", "planar2r", "--section", "C", "--quiet")
    assert rc == 0 and "C(q, q̇) = " in out and "c_112" not in out
    rc, out, _ = run(capsys, "derive", "planar2r", "--section", "C", "--christoffel", "--quiet")
    assert "c_112 = -a_1 lc_2 m_2 s_2" in out
    rc, out, _ = run(capsys, "derive", "planar2r", "--section", "christoffel", "--quiet")
    assert "c_112 = -a_1 lc_2 m_2 s_2" in out
    result = derive(symkin.load("stanford"), ["dynamics"], Options())
    out = result.text()
    assert not re.search(r"^c_\d{3} = ", out, re.M)
    lines = [ln for ln in out.splitlines() if re.match(r"\(C q̇\)_\d = ", ln)]
    assert [ln[:8] for ln in lines] == [f"(C q̇)_{i}" for i in range(1, 1 + len(lines))] and len(lines) >= 5
    data = json.loads(result.json())
    eq = {e["name"]: e["expr"] for e in data["equations"]}
    C = data["quantities"]["C"]
    names = {k for k, v in data["symbols"].items() if v.get("kind") == "joint velocity"}
    qd = [sp.Symbol(k) for k in sorted(names, key=lambda k: data["symbols"][k]["index"])]
    # (C q̇)_1 printed = Σ_j C_1j q̇_j of the full C
    row = sp.Add(*[sp.sympify(C[0][j]) * qd[j] for j in range(6)])
    assert sp.expand(sp.sympify(eq["Cqd[1]"]) - row) == 0


def test_body_only_and_several_sections(capsys):
    rc, full, _ = run(capsys, "derive", "planar2r", "--section", "M,g", "--format", "latex", "--quiet")
    rc, body, _ = run(capsys, "derive", "planar2r", "--section", "M", "--section", "g", "--format", "latex",
                      "--body-only", "--quiet")
    assert rc == 0 and r"\documentclass" in full and r"\documentclass" not in body
    assert r"\begin{document}" not in body and r"\usepackage" not in body
    assert "M(q) = " in body and "g(q) = " in body and "Equations of motion" not in body
    assert body.strip() in full
    rc, _, err = run(capsys, "derive", "planar2r", "--body-only", "--quiet")
    one_error(err)
    assert rc == 2


def test_element(capsys):
    rc, out, _ = run(capsys, "derive", "planar2r", "--element", "M_11", "--quiet")
    assert rc == 0
    # Spong's d11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I1 + I2, alone
    assert out.rstrip().endswith("M_11 = I_1 + I_2 + a_1² m_2 + 2 a_1 lc_2 m_2 c_2 + lc_1² m_1 + lc_2² m_2")
    assert "M_12" not in out and "g(q)" not in out
    rc, out, _ = run(capsys, "derive", "puma560", "--element", "M_33", "--format", "json", "--quiet")
    data = json.loads(out)
    (only,) = data["equations"]
    assert only["name"] == "M_33"
    used = {str(s) for s in sp.sympify(only["expr"]).free_symbols if str(s).startswith("K_")}
    assert used and used == {c["name"] for c in data["constants"]}       # the constants it uses, listed
    rc, out, _ = run(capsys, "derive", "planar2r", "--element", "g_2", "--quiet")
    assert out.rstrip().endswith("g_2 = 9.81 lc_2 m_2 c_12")
    for bad in ("M_31", "M_1", "X_11", "g_3"):
        rc, _, err = run(capsys, "derive", "planar2r", "--element", bad, "--quiet")
        one_error(err)
        assert rc == 2
