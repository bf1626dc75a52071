"""Exports of a robot with several tips: per-tip C functions ``NAME_fk_<tip>``,
``NAME_jacobian_<frame>_<tip>``, and the Python module's ``NAME.fk(q, link=...)``,
``NAME.jacobian(q, frame=..., link=...)`` and ``NAME.tips``, against the in-memory CasADi
functions (1e-12: the same expressions compiled), single states and batches, both backends."""
from __future__ import annotations

import numpy as np
import pytest

import symkin
from symkin.codegen import export as ex
from symkin.io.urdf import load_urdf_text
from test_codegen import HAVE_CC, WERROR, _import

TREE = """<?xml version="1.0"?>
<robot name="fork">
  <link name="base"/>
  <link name="torso"><inertial><mass value="3"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.05"/></inertial></link>
  <link name="left"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="right"><inertial><origin xyz="0 0.2 0"/><mass value="1.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
  <link name="left.tool"/>
  <joint name="waist" type="revolute"><parent link="base"/><child link="torso"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
  <joint name="shoulder_l" type="revolute"><parent link="torso"/><child link="left"/><origin xyz="0 0.2 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="5" velocity="1"/></joint>
  <joint name="shoulder_r" type="prismatic"><parent link="torso"/><child link="right"/><origin xyz="0 -0.2 0.3" rpy="0.3 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-0.2" upper="0.2" effort="5" velocity="1"/></joint>
  <joint name="wrist" type="fixed"><parent link="left"/><child link="left.tool"/><origin xyz="0.4 0 0" rpy="0 0.5 0"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    if not HAVE_CC:
        pytest.skip("no C compiler / make")
    robot = load_urdf_text(TREE, origin="fork.urdf")
    assert robot.tips == ["left.tool", "right"]
    out = tmp_path_factory.mktemp("tree") / "fork"
    res = ex.export(robot, out, cflags=WERROR)
    assert "libfork.so" in res.built
    return robot, out


@pytest.mark.parametrize("backend", ["extension", "ctypes"])
def test_the_module_offers_fk_and_jacobian_per_link(exported, backend):
    robot, out = exported
    mod = _import(out, "fork", None if backend == "extension" else "ctypes")
    assert mod.tips == ["left.tool", "right"] and mod.n == 3
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1, 1, (4, 3)) * [1, 1, 0.2]
    for tip in robot.tips:
        fk = robot.numeric("fk", link=tip)
        got = mod.fk(Q, link=tip)
        assert got.shape == (4, 4, 4)
        for k, q in enumerate(Q):
            assert np.abs(mod.fk(q, link=tip) - fk(q)).max() < 1e-12
            assert np.abs(got[k] - fk(q)).max() < 1e-12
            for frame in ("base", "space", "body"):
                J = robot.numeric("jacobian", frame=frame, link=tip)(q)
                assert np.abs(mod.jacobian(q, frame=frame, link=tip) - J).max() < 1e-12
    assert np.abs(mod.M(Q[0]) - robot.numeric("M")(Q[0])).max() < 1e-12
    with pytest.raises(ValueError, match="2 tips"):
        mod.fk(Q[0])
    with pytest.raises(ValueError, match="unknown link 'nowhere'"):
        mod.jacobian(Q[0], link="nowhere")
    with pytest.raises(ValueError, match="unknown Jacobian frame"):
        mod.jacobian(Q[0], frame="tool", link="right")


def test_the_header_documents_the_per_tip_functions(exported):
    _, out = exported
    h = (out / "fork.h").read_text()
    assert "Tool frames: left.tool, right" in h
    for name in ("fork_fk_left_tool", "fork_fk_right", "fork_jacobian_body_left_tool", "fork_jacobian_base_right"):
        assert f"int {name}(" in h
    assert "(link left.tool)" in h


def test_a_single_tip_robot_keeps_its_names(tmp_path):
    files = ex.render_files(symkin.load("planar2r"), targets=["python"])
    text = files["planar2r.py"]
    assert 'tips = ["tool"]' in text and "def jacobian(q, frame=\"base\", *, threads=1, dtype=None, out=None):" in text and "_LINKS" not in text
