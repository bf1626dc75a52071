"""Multi-target (whole-body) IK: ``symkin.ik(robot, {frame: target}, fixed=[...], weights=...)``.

Targets are the frames' poses at seeded random configurations (so they are reachable); checked
with symkin's forward kinematics, which tests/test_floating_pinocchio.py checks against Pinocchio:
talos on a free base with both feet fixed reaches hand poses (every one within 1e-5, feet moved
less than 1e-8 m, quaternion unit, joints within limits); the allegro hand reaches four fingertip
positions; the CLI's --target/--fixed."""
from __future__ import annotations

import json

import numpy as np
import pytest

import symkin
from helpers import TALOS_FEET as FEET, TALOS_HANDS as HANDS, one_error, run, talos_reach_configurations
from robot_data import robots_dir



def _path(rel):
    d = robots_dir()
    if d is None or not (d / rel).is_file():
        pytest.skip(f"example-robot-data does not ship {rel}")
    return str(d / rel)


@pytest.fixture(scope="module")
def talos():
    return symkin.load(_path("talos_data/robots/talos_full_v2.urdf"), floating_base=True,
                       lock={"gripper_left_joint": 0.0, "gripper_right_joint": 0.0})


def test_talos_feet_fixed_hands_reach(talos):
    r = talos
    fk = {n: r.numeric("fk", link=n) for n in FEET + HANDS}
    lo, hi = np.array(r.lower), np.array(r.upper)
    trials = 8
    q0, reach = talos_reach_configurations(r, np.random.default_rng(4), trials)
    solved, worst_foot = 0, 0.0
    for qt in reach:
        res = symkin.ik(r, {h: fk[h](qt) for h in HANDS}, q0=q0, fixed=FEET)
        for h in HANDS:
            T = fk[h](res.q)
            assert np.abs(T[:3, 3] - fk[h](qt)[:3, 3]).max() < 1e-5 or not res.success
        solved += res.success
        worst_foot = max(worst_foot, *(np.abs(fk[f](res.q)[:3, 3] - fk[f](q0)[:3, 3]).max() for f in FEET))
        assert abs(np.linalg.norm(res.q[3:7]) - 1) < 1e-12
        assert np.all(res.q[7:] >= lo[7:] - 1e-12) and np.all(res.q[7:] <= hi[7:] + 1e-12)
    assert solved == trials
    assert worst_foot < 1e-8
    # the compiled functions (C when a compiler is found) and CasADi's virtual machine take the same steps
    same = symkin.ik(r, {h: fk[h](qt) for h in HANDS}, q0=q0, fixed=FEET, backend="casadi")
    assert np.abs(same.q - res.q).max() < 1e-9 and same.iterations == res.iterations


def test_talos_pelvis_height_and_a_hand_position(talos):
    """Mixed targets: the base frame's position and one hand position (3-vectors), feet fixed, with weights."""
    r = talos
    q0 = r.neutral()
    q0[2] = 1.05
    fk = r.numeric("fk", link="base_link")
    target_base = fk(q0)[:3, 3] + [0.0, 0.0, -0.05]
    hand = r.numeric("fk", link=HANDS[0])(q0)[:3, 3] + [0.1, 0.05, 0.0]
    res = symkin.ik(r, {"base_link": target_base, HANDS[0]: hand}, q0=q0, fixed=FEET,
                    weights={"base_link": 10.0}, backend="casadi")
    assert res.success, res.errors
    assert np.abs(fk(res.q)[:3, 3] - target_base).max() < 1e-5
    assert np.isnan(res.errors[HANDS[0]][1])          # a position target has no rotation error


def test_allegro_four_fingertips():
    r = symkin.load(_path("allegro_hand_description/urdf/allegro_right_hand.urdf"))
    tips = list(r.tips)
    assert len(tips) == 4
    fk = {t: r.numeric("fk", link=t) for t in tips}
    rng = np.random.default_rng(9)
    lo, hi = np.array(r.lower), np.array(r.upper)
    ok = 0
    for _ in range(10):
        qt = rng.uniform(lo, hi)
        res = symkin.ik(r, {t: fk[t](qt)[:3, 3] for t in tips}, q0=(lo + hi) / 2, backend="casadi")
        ok += res.success and all(np.abs(fk[t](res.q)[:3, 3] - fk[t](qt)[:3, 3]).max() < 1e-5 for t in tips)
        assert np.all(res.q >= lo - 1e-12) and np.all(res.q <= hi + 1e-12)
    assert ok >= 9          # a target near a limit may have another, unreachable-from-the-seed branch


def test_errors():
    r = symkin.load("planar2r")
    with pytest.raises(ValueError, match="no link"):
        symkin.ik(r, {"nowhere": [1, 0, 0]})
    with pytest.raises(ValueError, match="both a target and fixed"):
        symkin.ik(r, {"tool": [1, 0, 0]}, fixed=["tool"])
    with pytest.raises(ValueError, match="position"):
        symkin.ik(r, {"tool": [1, 0]})
    with pytest.raises(ValueError, match="weights"):
        symkin.ik(r, {"tool": [1, 0, 0]}, weights={"tool": -1})


def test_cli_targets(capsys):
    path = _path("allegro_hand_description/urdf/allegro_right_hand.urdf")
    r = symkin.load(path)
    qt = (np.array(r.lower) + np.array(r.upper)) / 2 + 0.1
    args = []
    for t in r.tips[:2]:
        p = r.numeric("fk", link=t)(qt)[:3, 3]
        args += ["--target", f"{t}=" + ",".join(f"{x:.12f}" for x in p)]
    rc, out, err = run(capsys, "ik", path, *args, "--fixed", r.tips[2], "--json", "--backend", "casadi")
    data = json.loads(out)
    assert rc == 0 and data["success"] and set(data["errors"]) == set(r.tips[:3])
    rc, _, err = run(capsys, "ik", path, "--target", "link_3.0_tip=1,2")
    assert rc == 2 and "3 numbers" in one_error(err)
    rc, _, err = run(capsys, "ik", path, "--target", "nowhere=1,2,3")
    assert rc == 2 and "nowhere" in one_error(err)


def _compiler():
    from symkin.toolchain import find_compiler
    if find_compiler() is None:
        pytest.skip("no C compiler: the compiled descent cannot be built")


def test_compiled_and_numpy_descents_agree(talos):
    """backend="c" (the whole descent in generated C) and "casadi" (the NumPy loop on CasADi's virtual
    machine) take the same iterates: q within 1e-9, the same iteration and attempt counts. Talos with
    hand poses anywhere within the joint limits (so steps hold joints at limits and attempts restart),
    and the allegro hand with three fingertip positions and one fingertip fixed."""
    _compiler()
    r = talos
    fk = {n: r.numeric("fk", link=n) for n in FEET + HANDS}
    lo, hi = np.array(r.lower), np.array(r.upper)
    upper_body = [7 + k - 1 for k, name in enumerate(r.joint_names) if name.startswith(("arm_", "torso_"))]
    q0 = r.neutral()
    q0[2] = 1.05
    rng = np.random.default_rng(11)
    restarted = at_limit = 0
    for _ in range(2):
        qt = q0.copy()
        qt[upper_body] = rng.uniform(lo[upper_body], hi[upper_body])
        targets = {h: fk[h](qt) for h in HANDS}
        c = symkin.ik(r, targets, q0=q0, fixed=FEET, backend="c")
        py = symkin.ik(r, targets, q0=q0, fixed=FEET, backend="casadi")
        assert c.success and py.success
        assert np.abs(c.q - py.q).max() < 1e-9
        assert (c.iterations, c.attempts) == (py.iterations, py.attempts)
        restarted += c.attempts > 1
        at_limit += np.any((c.q[7:] == lo[7:]) | (c.q[7:] == hi[7:]))
    assert restarted and at_limit            # both paths of the loop were taken
    a = symkin.load(_path("allegro_hand_description/urdf/allegro_right_hand.urdf"))
    tips = list(a.tips)
    fka = {t: a.numeric("fk", link=t) for t in tips}
    lo, hi = np.array(a.lower), np.array(a.upper)
    rng = np.random.default_rng(3)
    q0 = (lo + hi) / 2
    for _ in range(2):
        qt = q0 + rng.uniform(-0.3, 0.3, a.n)
        targets = {t: fka[t](qt)[:3, 3] for t in tips[:3]}
        c = symkin.ik(a, targets, q0=q0, fixed=tips[3:], backend="c")
        py = symkin.ik(a, targets, q0=q0, fixed=tips[3:], backend="casadi")
        assert np.abs(c.q - py.q).max() < 1e-9
        assert (c.iterations, c.attempts, c.success) == (py.iterations, py.attempts, py.success)


URDF_ODD_NAME = """<robot name="odd">
  <link name="base"/>
  <link name="tip*/ int evil; /*"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="tip*/ int evil; /*"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_compiled_source_keeps_frame_names_in_comments(tmp_path):
    """A frame name is user text: in the generated C of the descent it stays inside its comment."""
    from symkin.codegen.ik_multi import render_multi_ik_c
    path = tmp_path / "odd.urdf"
    path.write_text(URDF_ODD_NAME)
    r = symkin.load(str(path))
    src = render_multi_ik_c(r, ["tip*/ int evil; /*"], [], 0.25)
    assert "Frames: tip* / int evil; / * (1 target first, then 0 fixed)." in src
    assert "*/ int evil" not in src


def test_the_tool_pose_of_a_floating_robot(tmp_path, capsys):
    """``symkin.ik(robot, T)`` and ``symkin ik ROBOT --pose / --target-q`` on a free-flyer robot (the hopper of
    tests/helpers.py): the tool target goes to the whole-body solver, ``--q0`` takes nq entries (with
    ``--degrees`` for the joints); ``--all`` is one error line. They were 'hopper_jacobian_base: an input has
    8 values, expected 9', an internal IndexError and '--q0 has 9 values; the robot has 8 joints'."""
    from helpers import HOPPER
    from symkin.inverse_kinematics.solver import solve
    spec = tmp_path / "hopper.yaml"
    spec.write_text(HOPPER)
    r = symkin.load(str(spec))
    fk = r.numeric("fk")
    qt = r.random_configuration(np.random.default_rng(21))
    res = symkin.ik(r, fk(qt))
    assert res.success and np.abs(fk(res.q) - fk(qt)).max() < 1e-5 and abs(np.linalg.norm(res.q[3:7]) - 1) < 1e-12
    with pytest.raises(ValueError, match=r"multi-DoF joints .*symkin.ik\(robot, \{frame: pose\}\)"):
        solve(r, fk(qt))
    text = ",".join(repr(float(x)) for x in np.r_[qt[:7], np.degrees(qt[7:])])      # --degrees: the joints in degrees
    q0 = "0,0,0,0,0,0,1,20,30"
    rc, out, err = run(capsys, "ik", str(spec), "--target-q", text, "--q0", q0, "--degrees", "--json")
    assert rc == 0, err
    got = json.loads(out)
    assert got["success"] and np.abs(fk(np.array(got["q"])) - fk(qt)).max() < 1e-5
    rc, out, err = run(capsys, "ik", str(spec), "--pose", "0.3,0.2,0.5,0.1,0.2,0.3", "--json")
    T = fk(np.array(json.loads(out)["q"]))
    assert rc == 0 and np.abs(T[:3, 3] - [0.3, 0.2, 0.5]).max() < 1e-5
    rc, _, err = run(capsys, "ik", str(spec), "--pose", "0.3,0.2,0.5,0.1,0.2,0.3", "--all")
    assert rc == 2 and "fixed-base chains" in one_error(err)
