"""symkin's dynamics against Pinocchio on the example-robot-data arms.

Pinocchio's model is the full model of the URDF (every body, the hand below the Panda's flange
included) reduced by ``buildReducedModel`` with the joints off the chain locked as symkin locks them
(``robot_data.reduced_pinocchio_model``), with symkin's gravity. Compared, on seeded random states:
``M`` vs ``crba``, ``g`` vs ``computeGeneralizedGravity``, ``C qd`` vs ``rnea(q, qd, 0) - g``,
``C`` vs ``computeCoriolisMatrix`` (Pinocchio's C is also the Christoffel one), ``tau`` vs
``rnea``, ``qdd`` (CRBA + LDL^T, and ABA) vs ``aba``. Pinocchio has no URDF friction in
``rnea``/``aba`` and no motor inertia, so symkin's rigid-body terms (``friction=False``) are
compared; the URDFs carry no rotor inertia. Tolerance 1e-8 relative to max(1, |reference|):
both sides compute in doubles from the same decimal constants (observed 2e-14 at worst).
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

import robot_data
from robot_data import ARMS
from symkin.io.urdf import load_urdf_text
from helpers import pinocchio_state  # noqa: E402

pin = pytest.importorskip("pinocchio")

TOL = 1e-8
SEED = 4242
N_STATES = 3


@functools.lru_cache(maxsize=None)
def setup(arm_id):
    _, rel, base, tip = next(a for a in ARMS if a[0] == arm_id)
    text = robot_data.urdf(rel).read_text()
    robot = load_urdf_text(text, origin=rel, base=base, tip=tip)
    model = robot_data.reduced_pinocchio_model(text, base, robot.tips)
    assert model.nv == robot.n
    model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
    f = {k: robot.function(k) for k in ("M", "C", "g")}
    f["tau"] = robot.function("tau", friction=False)
    f["qdd"] = robot.function("qdd", friction=False)
    f["qdd_aba"] = robot.function("qdd", friction=False, method="aba")
    return robot, model, f


def rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


@pytest.mark.parametrize("arm_id", [a[0] for a in ARMS])
def test_dynamics_match_pinocchio(arm_id):
    robot, model, f = setup(arm_id)
    data = model.createData()
    n = robot.n
    rng = np.random.default_rng(SEED)
    lo = np.maximum(np.array(robot.lower), -np.pi)
    hi = np.minimum(np.array(robot.upper), np.pi)
    for _ in range(N_STATES):
        q = rng.uniform(lo, hi)
        qd, qdd = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
        qp, cols = pinocchio_state(robot, model, q)
        v, a = np.zeros(n), np.zeros(n)
        v[cols], a[cols] = qd, qdd
        sel = np.ix_(cols, cols)

        M_pin = pin.crba(model, data, qp).copy()
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        assert rel(f["M"](q), M_pin[sel]) <= TOL
        g_pin = pin.computeGeneralizedGravity(model, data, qp)[cols]
        assert rel(np.array(f["g"](q)).ravel(), g_pin) <= TOL
        C = np.array(f["C"](q, qd))
        cqd_pin = pin.rnea(model, data, qp, v, np.zeros(n))[cols] - g_pin
        assert rel(C @ qd, cqd_pin) <= TOL
        C_pin = pin.computeCoriolisMatrix(model, data, qp, v)[sel]
        assert rel(C, C_pin) <= TOL
        tau_pin = pin.rnea(model, data, qp, v, a)[cols]
        assert rel(np.array(f["tau"](q, qd, qdd)).ravel(), tau_pin) <= TOL
        tau = rng.uniform(-5, 5, n)
        t = np.zeros(n)
        t[cols] = tau
        qdd_pin = pin.aba(model, data, qp, v, t)[cols]
        assert rel(np.array(f["qdd"](q, qd, tau)).ravel(), qdd_pin) <= TOL
        assert rel(np.array(f["qdd_aba"](q, qd, tau)).ravel(), qdd_pin) <= TOL
