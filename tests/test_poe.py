"""Product of exponentials: space and body forms against the chain's FK (Lynch & Park ch. 4)."""
import numpy as np
import pytest
import sympy as sp

import symkin
from symkin import lie
from symkin.engines import NUMPY
from symkin.io.spec import load_spec_text

# Lynch & Park, Example 4.1 (3R spatial open chain), L1 = L2 = 1, L3 = 0.5 -> home (L1 + L2... )
RRR_SPACE = """
name: rrr
convention: poe
parameters: {L1: 1.0, L2: 0.8, L3: 0.5}
home: {xyz: [L1 + L2 + L3, 0, 0]}
joints:
  - {name: t1, type: revolute, axis: [0, 0, 1], point: [0, 0, 0]}
  - {name: t2, type: revolute, axis: [0, 0, 1], point: [L1, 0, 0]}
  - {name: t3, type: revolute, axis: [0, 0, 1], point: [L1 + L2, 0, 0]}
"""
# the same arm with body-frame screws: B_i = Ad(M^-1) S_i, axes through (-(L2+L3), 0), (-L3, 0), (0, 0)
RRR_BODY = RRR_SPACE.replace("joints:", "screw_frame: body\njoints:").replace(
    "point: [0, 0, 0]}", "point: [-(L1 + L2 + L3), 0, 0]}", 1).replace(
    "point: [L1, 0, 0]}", "point: [-(L2 + L3), 0, 0]}").replace(
    "point: [L1 + L2, 0, 0]}", "point: [-L3, 0, 0]}")


def test_body_and_space_screw_specs_agree():
    a, b = load_spec_text(RRR_SPACE), load_spec_text(RRR_BODY)
    q = [0.3, -0.4, 1.1]
    assert np.allclose(a.numeric("fk")(q), b.numeric("fk")(q), atol=1e-14)
    for frame in ("base", "space", "body"):
        assert np.allclose(a.numeric("jacobian", frame=frame)(q), b.numeric("jacobian", frame=frame)(q), atol=1e-14)


def test_planar_rrr_closed_form():
    r = load_spec_text(RRR_SPACE)
    T = sp.simplify(r.forward_kinematics())
    t1, t2, t3 = r.q
    L1, L2, L3 = (r.symbol(k) for k in ("L1", "L2", "L3"))
    assert sp.simplify(T[0, 3] - (L1 * sp.cos(t1) + L2 * sp.cos(t1 + t2) + L3 * sp.cos(t1 + t2 + t3))) == 0


@pytest.mark.parametrize("name", ["planar2r", "stanford", "puma560", "panda"])
@pytest.mark.parametrize("form", ["space", "body"])
def test_poe_forms_equal_chain_fk(name, form):
    r = symkin.load(name)
    M, axes = r.screw_axes(form, numeric=True)
    M = np.array(M.evalf(), dtype=float)
    axes = [np.array(x.evalf(), dtype=float) for x in axes]
    rng = np.random.default_rng(11)
    for _ in range(3):
        q = rng.uniform(-1, 1, r.n)
        P = np.eye(4)
        for xi, qi in zip(axes, q):
            P = P @ lie.exp_twist(xi, qi, NUMPY)
        T = P @ M if form == "space" else M @ P
        assert np.allclose(T, r.numeric("fk")(q), atol=1e-12)


def test_space_screws_of_2r_are_textbook():
    r = symkin.load("planar2r")
    M, S = r.screw_axes("space")
    a1 = r.symbol("a1")
    assert list(S[0]) == [0, 0, 0, 0, 0, 1]
    assert sp.simplify(S[1] - sp.Matrix([0, -a1, 0, 0, 0, 1])) == sp.zeros(6, 1)
    assert sp.simplify(r.poe_forward_kinematics("body") - r.forward_kinematics()) == sp.zeros(4, 4)
