"""MuJoCo Menagerie's Robotiq 2F-85 (tests/data/mjcf/robotiq_2f85_nomesh.xml: Menagerie's 2f85.xml with
its meshes stripped, the bodies' explicit inertials kept; BSD-2-Clause, attribution in the file).

Its linkage is closed by two ``<connect>`` equalities (coupler on follower, both moving) and the drivers
are coupled by a ``<joint>`` equality: symkin reads 8 joints, 2 x 2 + 1 rows (the loops are planar: the
out-of-plane rows are left out, said), 3 DoF (the 2F-85 is underactuated: the fingertips adapt).

Against MuJoCo's ``mj_forward`` at seeded assembled states inside the joint ranges (so no limit is
active), with the fixed tendon's actuator off (``mjDSBL_ACTUATION``: its servo bias is a state-dependent
force symkin names and does not model) and the spring links' joint stiffness zeroed (named, not
modelled):

* with ``<flag equality="disable">`` MuJoCo's ``qacc`` equals symkin's open tree to 1e-9 (the tree:
  inertials, armature, damping, the same);
* the closed-loop accelerations are far from the open tree's (more than 50 % relative);
* MuJoCo's equalities are soft: its ``qacc`` differs from symkin's rigid constrained one by its
  regularisation, about ``(1 - d)/d`` for the impedance ``d`` (solimp): 4-6 % with Menagerie's
  ``solimp="0.95 0.99 0.001"`` (d = 0.95 at zero violation), 0.8e-4 to 1.2e-4 with ``0.9999 0.9999``
  (MuJoCo's largest impedance; asserted below 3e-4): the gap falls by at least 5x (about 500x seen)
  and tenfold per decade of ``1 - d`` (0.999 -> 0.9999: between 8x and 12x), the first-order
  convergence to the rigid limit. Relative differences are max |a - b| / max(1, max |b|).

The exact (rigid) reference: without the ``<joint>`` coupling (Pinocchio's constraint models have none),
the two ``<connect>`` loops as CONTACT_3D models between the follower's and the coupler's joints
(tests/pin_constraints.py) give ``pin.constraintDynamics``'s ``qdd`` and ``lambda`` to 1e-9 relative.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import symkin
from symkin.errors import SpecWarning

from pin_constraints import constrained_dynamics, constraint_models, pinocchio_model

mujoco = pytest.importorskip("mujoco")

PATH = Path(__file__).parent / "data" / "mjcf" / "robotiq_2f85_nomesh.xml"
MENAGERIE = "0.95 0.99 0.001"          # Menagerie's solimp of the three equalities


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.fixture(scope="module")
def robotiq():
    with pytest.warns(SpecWarning) as record:
        r = symkin.load(str(PATH))
    return r, "\n".join(str(w.message) for w in record)


def _mujoco(solimp=MENAGERIE, equality=True):
    text = PATH.read_text()
    assert text.count(f'solimp="{MENAGERIE}"') == 3
    m = mujoco.MjModel.from_xml_string(text.replace(f'solimp="{MENAGERIE}"', f'solimp="{solimp}"'))
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    if not equality:
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_EQUALITY)
    m.jnt_stiffness[:] = 0
    return m


def _states(robot, m, k=3):
    """``k`` assembled states (seeded) with every joint at least 0.01 rad inside MuJoCo's range."""
    rng = np.random.default_rng(11)
    S = robot.numeric("null_space")
    lo, hi = m.jnt_range[:, 0] + 0.01, m.jnt_range[:, 1] - 0.01
    out = []
    while len(out) < k:
        q = symkin.assemble(robot, rng.uniform(-0.2, 0.2, 3), seed=np.zeros(robot.n))
        if np.all((q > lo) & (q < hi)):
            out.append((q, (S(q) @ rng.normal(size=3)).ravel() * 0.1, rng.normal(size=robot.n) * 0.01))
    return out


def _qacc(m, q, v, tau):
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, v, tau
    mujoco.mj_forward(m, d)
    return d.qacc.copy()


def test_the_2f85_loads_as_a_closed_linkage_and_names_what_it_leaves_out(robotiq):
    r, warned = robotiq
    assert r.n == 8 and r.constraint_rows == ["equality0.x", "equality0.z", "equality1.x", "equality1.z",
                                              "equality2"]
    assert len(r.independent_coordinates()) == 3
    assert any("closed loops from <equality>" in n for n in r.notes)
    for word in ("joint stiffness", "tendons split", "actuators fingers_actuator", "equality0.y, equality1.y left out"):
        assert word in warned and any(word in n for n in r.notes), word


def test_the_2f85_converges_to_mujocos_accelerations_as_its_equalities_stiffen(robotiq):
    r, _ = robotiq
    models = {s: _mujoco(s) for s in (MENAGERIE, "0.999 0.999 0.001", "0.9999 0.9999 0.001")}
    free = _mujoco(equality=False)
    qdd, qdd_open = r.numeric("qdd"), r.open_tree().numeric("qdd")
    for q, v, tau in _states(r, free):
        closed, opened = qdd(q, v, tau), qdd_open(q, v, tau)
        assert _rel(opened, _qacc(free, q, v, tau)) < 1e-9             # the same tree as MuJoCo's
        assert _rel(opened, closed) > 0.5                               # the loops change everything
        gap = {s: _rel(_qacc(m, q, v, tau), closed) for s, m in models.items()}
        stiff = gap["0.9999 0.9999 0.001"]
        assert stiff < 3e-4                                             # 0.8e-4 to 1.2e-4 seen
        assert gap[MENAGERIE] / stiff >= 5
        assert 8 < gap["0.999 0.999 0.001"] / stiff < 12


def test_the_2f85_loops_equal_pinocchios_rigid_constrained_dynamics(tmp_path):
    text = PATH.read_text()
    start = text.index("<joint joint1=")
    path = tmp_path / "2f85_loops.xml"
    path.write_text(text[:start] + text[text.index("/>", start) + 2:])
    with pytest.warns(SpecWarning):
        r = symkin.load(str(path))
    assert r.constraint_rows == ["equality0.x", "equality0.z", "equality1.x", "equality1.z"]
    model, frames = pinocchio_model(r)
    cms = constraint_models(r, model, frames)
    qdd, lam, S = r.numeric("qdd"), r.numeric("constraint_forces"), r.numeric("null_space")
    viscous = np.array([float(j.viscous) for j in r.joints])          # MJCF damping: in symkin's h
    rng = np.random.default_rng(12)
    for _ in range(3):
        q = symkin.assemble(r, rng.uniform(-0.2, 0.2, 4), seed=np.zeros(r.n))
        v = (S(q) @ rng.normal(size=4)).ravel()
        tau = rng.normal(size=r.n) * 0.01
        ddq, lam_pin = constrained_dynamics(model, cms, q, v, tau - viscous * v, mu=1e-12)
        assert _rel(qdd(q, v, tau), ddq) < 1e-9
        assert _rel(lam(q, v, tau), lam_pin[[0, 2, 3, 5]]) < 1e-9          # the in-plane rows x, z
