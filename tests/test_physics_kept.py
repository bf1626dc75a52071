"""Physics is never dropped silently, and bodies that cannot matter do not refuse a file (issue 24).

* A URDF link with mass 0 and an inertia keeps the inertia, as Pinocchio's URDF parser does, and a
  note names it (it was dropped: M₁₁ 0.1 where Pinocchio gives 5.1; example-robot-data's Bolt feet
  put M off by 8e-7 and q̈ by 1.4e-3).
* Positive semi-definiteness is relative to the inertia's scale (``ixx = -9e-10, iyy = izz = 1e-9``,
  eigenvalue -0.9 times the largest, was accepted by an absolute 1e-9).
* A non-physical inertia on a body that cannot affect the modelled dynamics (fixed to the base,
  above ``--base``) is a note, not a refusal: TIAGo's 1e-6 kg antennas, fixed to its base, refused
  tiago.urdf, tiago_no_hand.urdf and tiago_dual.urdf entirely; Pinocchio loads them.

Oracle: Pinocchio on the same files (``buildModelFromXML``; the full model reduced at the same locks,
``robot_data.reduced_pinocchio_model``), ``M``, ``g``, ``C q̇``, ``tau`` and ``qdd`` at seeded random
states to 1e-9 relative to max(1, |ref|) (observed: 2e-14 at worst).
"""
from __future__ import annotations

import numpy as np
import pytest

import robot_data
import symkin
from helpers import one_error, run
from symkin.errors import SpecError
from symkin.io.spec import load_spec_text
from symkin.io.urdf import load_urdf_text

pin = pytest.importorskip("pinocchio")

REL = 1e-9
TIAGO = "tiago_description/robots/{}.urdf"
ANTENNA = "base_antenna_left_link"


def _inertial(mass, ixx, iyy, izz, xyz="0 0 0"):
    return (f'<inertial><origin xyz="{xyz}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>')


def _arm(l1, l2="", base="", extra_links=""):
    lim = '<limit lower="-2" upper="2" effort="5" velocity="1"/>'
    return (f'<robot name="arm"><link name="world"/><link name="base">{base}</link><link name="l1">{l1}</link>'
            f'<link name="l2">{l2}</link>{extra_links}'
            '<joint name="fix" type="fixed"><parent link="world"/><child link="base"/></joint>'
            f'<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>{lim}</joint>'
            '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>'
            f'<axis xyz="0 0 1"/>{lim}</joint></robot>')


def test_a_massless_link_keeps_its_inertia_as_in_pinocchio():
    text = _arm(_inertial(0, 5, 5, 5), _inertial(1, 0.1, 0.1, 0.1))
    robot = load_urdf_text(text, origin="arm.urdf")
    assert any("massless" in n and "l1" in n for n in robot.notes), robot.notes
    model = pin.buildModelFromXML(text)
    q = np.array([0.4, -0.7])
    M_pin = pin.crba(model, model.createData(), q)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    M = np.asarray(robot.numeric("M")(q), dtype=float)
    assert M[0, 0] == pytest.approx(5 + 0.1 + 0.3 ** 2, rel=1e-12)          # izz1 + izz2 + m2 0.3²
    assert np.abs(M - M_pin).max() <= REL * max(1.0, np.abs(M_pin).max())


def test_the_bolt_feet_count():
    """Bolt's FL_FOOT / FR_FOOT: mass 0 and an inertia, fixed below the knees."""
    rel = "bolt_description/robots/bolt.urdf"
    robot = symkin.load(str(robot_data.urdf(rel)))
    assert robot.n == 6 and any("massless" in n and "FL_FOOT" in n for n in robot.notes), robot.notes
    model = robot_data.reduced_pinocchio_model(robot_data.urdf(rel).read_text(), None, robot.tips)
    err = robot_data.pinocchio_errors(robot, model, seed=24, states=3, frames=[])
    assert max(err.values()) < REL, err


@pytest.mark.parametrize("name, tip, n", [("tiago_no_hand", None, 12), ("tiago", "arm_tool_link", 8)])
def test_tiago_loads_and_equals_pinocchio(name, tip, n):
    """The antennas (1e-6 kg, fixed to the base) are a note; the dynamics equal Pinocchio's."""
    rel = TIAGO.format(name)
    robot = symkin.load(str(robot_data.urdf(rel)), tip=tip)
    assert robot.n == n
    note = next(x for x in robot.notes if "not physical" in x)
    assert ANTENNA in note and "positive semi-definite" in note
    model = robot_data.reduced_pinocchio_model(robot_data.urdf(rel).read_text(), None, robot.tips)
    err = robot_data.pinocchio_errors(robot, model, seed=24, states=2, frames=[])
    assert max(err.values()) < REL, err


def test_the_whole_tiago_dual_loads_and_equals_pinocchio():
    """101 moving joints (two arms, two hands, head, torso, wheels, casters): over the old limit of
    100, within MAX_JOINTS. M, g, tau and the articulated-body qdd (which builds in linear time) at two
    seeded states, against Pinocchio's model of the same file."""
    rel = TIAGO.format("tiago_dual")
    robot = symkin.load(str(robot_data.urdf(rel)))
    assert robot.n == 101 and any(ANTENNA in x for x in robot.notes)
    model = robot_data.reduced_pinocchio_model(robot_data.urdf(rel).read_text(), None, robot.tips)
    assert model.nv == 101
    err = robot_data.pinocchio_errors(robot, model, seed=24, states=2, frames=[],
                                      quantities=("M", "g", "tau", "qdd"), qdd_method="aba")
    assert max(err.values()) < REL, err


def test_the_whole_tiago_loads():
    robot = symkin.load(str(robot_data.urdf(TIAGO.format("tiago"))))
    assert robot.n == 48 and any(ANTENNA in x for x in robot.notes)


# ---------------------------------------------------------------------------------------------- PSD

BAD = _inertial(1, -9e-10, 1e-9, 1e-9)


def test_psd_is_relative_to_the_scale_of_the_inertia():
    with pytest.raises(SpecError, match=r"link 'l1' <inertial> <inertia>: .*not positive semi-definite"):
        load_urdf_text(_arm(BAD, _inertial(1, 0.1, 0.1, 0.1)))
    spec = ("name: arm\nconvention: dh\njoints:\n  - {name: q1, type: revolute, a: 1, alpha: 0, d: 0, theta: 0,\n"
            "     link: {mass: 1, com: [0, 0, 0], inertia: [-9e-10, 1e-9, 1e-9, 0, 0, 0]}}\n")
    with pytest.raises(SpecError, match="not positive semi-definite"):
        load_spec_text(spec)


@pytest.mark.parametrize("values", [(1e-6, 1, 1), (0, 0, 0), (-1e-20, 1e-20, 1e-20), (1, 2, 3)])
def test_physical_or_numerically_zero_inertias_pass(values):
    """A thin rod (1e-6 of the largest), zero, rounding noise at 1e-20 (iCub's files), a triangle."""
    load_urdf_text(_arm(_inertial(1, *values), _inertial(1, 0.1, 0.1, 0.1)))


def test_a_bad_inertia_fixed_to_the_base_or_above_it_is_a_note():
    sensor = ('<link name="sensor">' + BAD + '</link>'
              '<joint name="s" type="fixed"><parent link="base"/><child link="sensor"/></joint>')
    robot = load_urdf_text(_arm(_inertial(1, 0.1, 0.1, 0.1), _inertial(1, 0.1, 0.1, 0.1), extra_links=sensor))
    assert any("link 'sensor'" in n and "ignored" in n for n in robot.notes), robot.notes
    text = _arm(_inertial(1, 0.1, 0.1, 0.1), _inertial(1, 0.1, 0.1, 0.1), base=BAD)
    robot = load_urdf_text(text, base="l1")                          # 'base' is above the model
    assert robot.n == 1 and any("link 'base'" in n for n in robot.notes), robot.notes


def test_a_bad_inertia_that_moves_is_one_error_line(capsys, tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(_arm(_inertial(1, 0.1, 0.1, 0.1), BAD))
    rc, out, err = run(capsys, "eval", str(path), "fk", "--q", "0,0")
    assert rc == 2 and "link 'l2'" in one_error(err) and "positive semi-definite" in err


def test_a_link_not_physical_alone_counts_through_its_body():
    """On a floating base the TIAGo antennas move with the base: their inertias (not positive semi-definite
    alone) are judged with the base body's (a note; test_floating_pinocchio.py compares the dynamics with
    Pinocchio). A link whose body stays not physical with it is still the link's error."""
    robot = symkin.load(str(robot_data.urdf(TIAGO.format("tiago_no_hand"))), floating_base=True)
    note = next(x for x in robot.notes if "not physical alone" in x)
    assert ANTENNA in note and "positive semi-definite" in note and robot.nv == 18
    heavy = _inertial(2, 0.1, 0.1, 0.1)
    extra = '<link name="tag">{}</link><joint name="fix_tag" type="fixed"><parent link="l1"/><child link="tag"/></joint>'
    kept = load_urdf_text(_arm(heavy, heavy, extra_links=extra.format(_inertial(1e-6, -1e-9, 1e-9, 2e-9))))
    assert any("not physical alone" in n and "link 'tag'" in n for n in kept.notes), kept.notes
    with pytest.raises(SpecError, match=r"link 'tag' <inertial> <inertia>: .*not positive semi-definite"):
        load_urdf_text(_arm(heavy, heavy, extra_links=extra.format(_inertial(1, -5, 0.1, 0.1))))
