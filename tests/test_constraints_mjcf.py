"""MJCF closed loops and the never-silent rule.

* ``tests/data/mjcf/linkage_gripper.xml`` (the Robotiq 2F-85's linkage: two planar four-bars closed by
  ``<connect>``, the drivers coupled by ``<joint>``): constrained ``qdd`` and the generalized constraint
  force ``Phi_q^T lambda`` vs Pinocchio's constrained dynamics (the ``<connect>`` loops as CONTACT_3D,
  the joint coupling left out of both models) to 1e-9 relative; vs MuJoCo's soft equality constraints
  made as stiff as MuJoCo allows (``solref="0.002 1"``, ``solimp="0.9999 0.9999 0.001"``: impedance
  d = 0.9999, MuJoCo's cap mjMAXIMP) with all three equalities: MuJoCo's ``qacc`` differs from the rigid
  one by its regularisation ``R = (1 - d)/d diag(A)``, here up to 5 % (4e-2 observed), and the difference
  falls tenfold from d = 0.999 to d = 0.9999 (first order in 1 - d: symkin's is the rigid limit).
* Never silent: MuJoCo's own test model (an equality, tendons, actuators, gravcomp, fluid forces)
  names each in ``robot.notes`` and a warning; ``<flag gravity="disable" damper="disable">`` is modelled;
  a ``<tendon>`` equality is an error; ``--ignore-constraints`` keeps the open tree and says so.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import symkin
from symkin.errors import SpecError, SpecWarning

from helpers import one_error, run
from pin_constraints import constrained_dynamics, constraint_models, pinocchio_model

mujoco = pytest.importorskip("mujoco")

DATA = Path(__file__).parent / "data" / "mjcf"
GRIPPER = DATA / "linkage_gripper.xml"
MUJOCO_MODEL = Path(mujoco.__file__).parent / "testdata" / "model.xml"


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.fixture(scope="module")
def gripper():
    with pytest.warns(SpecWarning, match="right_loop.y, left_loop.y left out"):
        return symkin.load(str(GRIPPER))


def _states(robot, rng, k=3):
    S = robot.numeric("null_space")
    for _ in range(k):
        q = symkin.assemble(robot, [rng.uniform(-0.3, 0.3)])
        v = (S(q) @ rng.normal(size=1)).ravel()
        yield q, v, rng.normal(size=robot.n) * 0.01


def test_gripper_is_a_one_dof_closed_linkage(gripper):
    assert gripper.n == 6 and gripper.constraint_rows == ["right_loop.x", "right_loop.z", "left_loop.x",
                                                          "left_loop.z", "mirror"]
    assert any("closed loops from <equality>" in n for n in gripper.notes)
    q = symkin.assemble(gripper, [0.2])
    assert np.max(np.abs(gripper.numeric("constraint")(q))) < 1e-12
    np.testing.assert_allclose(q[3:], q[:3], atol=1e-12)           # the mirror coupling, both fingers alike


def test_gripper_without_the_coupling_equals_pinocchio(tmp_path):
    text = GRIPPER.read_text()
    start = text.index("<joint name=\"mirror\"")
    text = text[:start] + text[text.index("/>", start) + 2:]
    path = tmp_path / "gripper_loops.xml"
    path.write_text(text)
    with pytest.warns(SpecWarning):
        r = symkin.load(str(path))
    model, frames = pinocchio_model(r)
    cms = constraint_models(r, model, frames)
    rng = np.random.default_rng(5)
    S = r.numeric("null_space")
    Phi, qdd, lam = r.numeric("constraint_jacobian"), r.numeric("qdd"), r.numeric("constraint_forces")
    for _ in range(3):
        q = symkin.assemble(r, rng.uniform(-0.3, 0.3, 2))
        v = (S(q) @ rng.normal(size=2)).ravel()
        tau = rng.normal(size=6) * 0.01
        ddq, lam_pin = constrained_dynamics(model, cms, q, v, tau, mu=1e-12)
        assert _rel(qdd(q, v, tau), ddq) < 1e-9
        # the generalized constraint force J^T lambda = M ddq + h - tau, from Pinocchio's own M and h
        import pinocchio as pin
        data = model.createData()
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        force = M @ ddq + pin.nonLinearEffects(model, data, q, v) - tau
        assert _rel(Phi(q).T @ lam(q, v, tau), force) < 1e-9


def test_gripper_equals_mujoco_with_stiff_equalities(gripper):
    text = GRIPPER.read_text()
    models = {d0: mujoco.MjModel.from_xml_string(text.replace("0.9999 0.9999", f"{d0} {d0}"))
              for d0 in ("0.999", "0.9999")}
    rng = np.random.default_rng(6)
    qdd = gripper.numeric("qdd")
    for q, v, tau in _states(gripper, rng):
        err = {}
        for d0, m in models.items():
            d = mujoco.MjData(m)
            d.qpos[:] = q
            d.qvel[:] = v
            d.qfrc_applied[:] = tau
            mujoco.mj_forward(m, d)
            err[d0] = _rel(d.qacc, qdd(q, v, tau))
        assert err["0.9999"] < 5e-2
        assert 8 < err["0.999"] / err["0.9999"] < 12


def test_mujoco_test_model_names_what_symkin_does_not_model():
    with pytest.warns(SpecWarning) as record:
        r = symkin.load(str(MUJOCO_MODEL), tip="body9")
    text = "\n".join(str(w.message) for w in record)
    for word in ("tendons", "fluid forces", "actuators", 'energy="enable"', 'fwdinv="enable"'):
        assert word in text and any(word in n for n in r.notes), word
    assert any("gravcomp modelled" in n and "head (0.5)" in n for n in r.notes)      # modelled: a note
    # its <weld> holds a free body that is locked off the chains: left out, and said
    assert any("equality0" in n for n in r.notes) and r.constraints == []


FLAGS = """<mujoco model="flags">
  <option><flag gravity="disable" damper="disable"/></option>
  <worldbody><body name="a"><joint name="j" type="hinge" axis="0 1 0" damping="0.3"/>
    <inertial pos="0.1 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/></body></worldbody>
</mujoco>"""


def test_gravity_and_damper_flags_are_modelled(tmp_path):
    path = tmp_path / "flags.xml"
    path.write_text(FLAGS)
    r = symkin.load(str(path))
    assert list(r.gravity) == [0, 0, 0] and r.joints[0].viscous == 0
    assert any('gravity="disable"' in n and 'damper="disable"' in n for n in r.notes)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.qfrc_applied[:] = [0.4], [1.5], [0.2]
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(r.numeric("qdd")([0.4], [1.5], [0.2]), d.qacc, atol=1e-12)


GRAVCOMP = """<mujoco model="gc">
  <worldbody>
    <body name="a" pos="0 0 0.5">
      <joint name="j1" type="hinge" axis="0 1 0" damping="0.1"/>
      <inertial pos="0.1 0 0.05" mass="1.0" diaginertia="1e-3 2e-3 3e-3"/>
      <body name="b" pos="0.3 0 0" gravcomp="0.5">
        <joint name="j2" type="hinge" axis="1 0 0"/>
        <inertial pos="0.1 0.02 0" mass="0.7" diaginertia="1e-3 1e-3 1e-3"/>
        <body name="c" pos="0.2 0 0" gravcomp="1">
          <inertial pos="0.05 0 0" mass="0.3" diaginertia="1e-4 1e-4 1e-4"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def test_gravcomp_is_modelled_as_mujoco_applies_it(tmp_path):
    """MuJoCo's passive qfrc_gravcomp, folded into g(q): qdd equals MuJoCo's qacc, and tau inverts it
    (1e-9 relative), with a half-compensated body and a floating welded one; P + P_c is the potential."""
    path = tmp_path / "gc.xml"
    path.write_text(GRAVCOMP)
    r = symkin.load(str(path))
    assert any("gravcomp modelled" in n and "b (0.5), c (1)" in n for n in r.notes)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(8)
    for _ in range(3):
        q, v, tau = rng.uniform(-2, 2, 2), rng.normal(size=2), rng.normal(size=2)
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, v, tau
        mujoco.mj_forward(m, d)
        assert _rel(r.numeric("qdd")(q, v, tau), d.qacc) < 1e-9
        assert _rel(r.numeric("tau")(q, v, d.qacc), tau) < 1e-9
        assert _rel(r.numeric("g", method="lagrange")(q), r.numeric("g")(q)) < 1e-12
    # the potential's gradient is g (finite differences, 1e-6)
    P, g, q, h = r.numeric("potential_energy"), r.numeric("g"), np.array([0.3, -0.4]), 1e-6
    fd = [(P(q + h * e) - P(q - h * e)) / (2 * h) for e in np.eye(2)]
    np.testing.assert_allclose(fd, g(q), atol=1e-6)


def test_tendon_equality_is_an_error_and_ignore_constraints_keeps_the_open_tree(tmp_path, capsys):
    text = GRIPPER.read_text().replace("<equality>", "<equality><tendon tendon1=\"t\"/>").replace(
        "</worldbody>", "</worldbody><tendon><fixed name=\"t\"><joint joint=\"right_driver_joint\" coef=\"1\"/>"
                        "</fixed></tendon>")
    path = tmp_path / "tendon.xml"
    path.write_text(text)
    with pytest.raises(SpecError, match="tendon"):
        symkin.load(str(path))
    rc, out, err = run(capsys, "eval", str(path), "M", "--q", "0,0,0,0,0,0")
    assert rc == 2 and "--ignore-constraints" in one_error(err)
    with pytest.warns(SpecWarning, match="tendons"):
        r = symkin.load(str(path), ignore_constraints=True)
    assert r.constraints == [] and any("--ignore-constraints" in n for n in r.notes)
    rc, out, err = run(capsys, "eval", str(GRIPPER), "qdd", "--q", "0,0,0,0,0,0", "--qd", "0,0,0,0,0,0",
                       "--tau", "0,0,0,0,0,0", "--ignore-constraints", "--json")
    assert rc == 0
