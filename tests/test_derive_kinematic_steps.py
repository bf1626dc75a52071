"""``symkin derive --steps`` (issue 28): the forward kinematics as running products T_0^i = T_0^(i−1) A_i,
the Jacobian column by column (z_(i−1) × (o_n − o_(i−1)); z_(i−1), or z_(i−1); 0 for a prismatic
joint) and the statics τ = Jᵀ F, each step from the one before; checked against the numeric
forward kinematics and Jacobian, and against Spong's closed forms for the planar elbow."""
from __future__ import annotations

import json

import numpy as np
import pytest
import sympy as sp

import symkin
from helpers import run
from symkin.report.derivation import Options, derive
from symkin.report.kinematic_steps import FORCE, kinematic_steps


def _zero(e):
    """``e`` is 0 once its sums of angles are expanded (cheap, exact)."""
    return sp.expand(sp.expand_trig(e)) == 0


def test_planar2r_matches_spong(capsys):
    """Spong, Hutchinson & Vidyasagar (the two-link planar elbow of ch. 3 and 4): T_0^2 of the planar elbow, its Jacobian columns
    and τ = Jᵀ F in closed form, quoted here; and the printed worked solution shows them."""
    r = symkin.load("planar2r")
    q1, q2 = r.q
    a1, a2 = [next(s for s in r.parameters if str(s) == n) for n in ("a1", "a2")]
    s = kinematic_steps(r)
    c1, s1, c12, s12 = sp.cos(q1), sp.sin(q1), sp.cos(q1 + q2), sp.sin(q1 + q2)
    spong_T = sp.Matrix([[c12, -s12, 0, a1 * c1 + a2 * c12], [s12, c12, 0, a1 * s1 + a2 * s12],
                         [0, 0, 1, 0], [0, 0, 0, 1]])
    assert all(_zero(x) for x in s.T[-1] - spong_T)
    spong_J = sp.Matrix([[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12],
                         [0, 0], [0, 0], [0, 0], [1, 1]])
    assert all(_zero(x) for x in sp.Matrix.hstack(*s.columns) - spong_J)
    fx, fy, nz = FORCE[0], FORCE[1], FORCE[5]
    spong_tau = [(-a1 * s1 - a2 * s12) * fx + (a1 * c1 + a2 * c12) * fy + nz, -a2 * s12 * fx + a2 * c12 * fy + nz]
    assert all(_zero(t - e) for t, e in zip(s.torque(), spong_tau))
    rc, out, _ = run(capsys, "derive", "planar2r", "--section", "fk_steps,jacobian_steps,statics", "--quiet")
    assert rc == 0
    assert "T_0^2 = T_0^1 A_2 = " in out and "a_1 c_1 + a_2 c_12" in out
    assert "J_1 = [z_0 × (o_2 − o_0); z_0] = " in out and "J_2 = [z_1 × (o_2 − o_1); z_1] = " in out
    assert "τ = Jᵀ F = " in out and "det J = a_1 a_2 s_2" in out
    # the printed τ = Jᵀ F (JSON) is Spong's
    tau = json.loads(derive(r, ["statics"], Options()).json())["quantities"]["steps_statics"]
    names = {str(x): x for x in list(r.parameters) + list(r.q) + list(FORCE)}
    assert all(_zero(sp.sympify(t, locals=names) - e) for t, e in zip(tau, spong_tau))


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda"])
def test_last_step_is_the_numeric_pose_and_jacobian(name):
    """DH with a tool (Puma), a prismatic joint (Stanford), modified DH (Panda): T_0^n and the
    columns equal symkin's numeric forward kinematics and base-frame Jacobian at seeded states."""
    r = symkin.load(name)
    s = kinematic_steps(r, numeric=True)
    fk, jac = r.numeric("fk"), r.numeric("jacobian", frame="base")
    T = sp.lambdify(list(r.q), s.T[-1], "numpy")
    J = sp.lambdify(list(r.q), sp.Matrix.hstack(*s.columns), "numpy")
    rng = np.random.default_rng(28)
    for _ in range(3):
        q = rng.uniform(-2.0, 2.0, r.n)
        assert np.allclose(np.array(T(*q), dtype=float), np.asarray(fk(q), dtype=float), atol=1e-12)
        assert np.allclose(np.array(J(*q), dtype=float), np.asarray(jac(q), dtype=float), atol=1e-12)
