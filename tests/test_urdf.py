"""The URDF loader: chain selection, joint types, folding, inertials, limits, and errors.

The expected numbers are written from the URDF specification (``origin`` is
``Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)``, the joint moves the child frame about/along
``axis`` given in the child frame) with plain NumPy, independent of symkin.lie.
Tolerances: 1e-12 for products of a few rotations in double precision.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from symkin.cli import main
from symkin.io.expr import SpecError
from symkin.model import Convention, JointType
from symkin.io.spec import SpecWarning
from symkin.io.urdf import load_urdf_text, sanitize_name

TOL = 1e-12


# ------------------------------------------------------------------ NumPy reference


def rot(axis, angle):
    """Rodrigues, NumPy."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def origin(xyz, rpy):
    T = np.eye(4)
    T[:3, :3] = rot([0, 0, 1], rpy[2]) @ rot([0, 1, 0], rpy[1]) @ rot([1, 0, 0], rpy[0])
    T[:3, 3] = xyz
    return T


def motion(kind, axis, q):
    T = np.eye(4)
    if kind == "prismatic":
        T[:3, 3] = np.asarray(axis, float) / np.linalg.norm(axis) * q
    else:
        T[:3, :3] = rot(axis, q)
    return T


def num(M):
    return np.array(sp.Matrix(M).evalf(), dtype=float)


# ------------------------------------------------------------------ URDF builders


def link(name, inertial=""):
    return f'<link name="{name}">{inertial}</link>'


def joint(name, jtype, parent, child, xyz="0 0 0", rpy="0 0 0", axis=None, extra=""):
    ax = f'<axis xyz="{axis}"/>' if axis is not None else ""
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{ax}{extra}</joint>')


def robot(*items, name="test_bot"):
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(items) + "\n</robot>\n"


LIM = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'

# world -fixed-> base -j1 (rev z)-> l1 -fix-> l1b -j2 (prismatic x)-> l2 -fixed-> tool
FOLD = robot(
    link("world"), link("base"), link("l1"), link("l1b"), link("l2"), link("tool"),
    joint("mount", "fixed", "world", "base", "0.1 0.2 0.3", "0.3 -0.2 0.1"),
    joint("j1", "revolute", "base", "l1", "0 0 0.5", "0 0.4 0", "0 0 1", LIM),
    joint("mid", "fixed", "l1", "l1b", "0.25 0 0", "1.5707963267948966 0 0"),
    joint("j2", "prismatic", "l1b", "l2", "0 0.1 0", "0 0 0.2", "1 0 0",
          '<limit lower="-0.2" upper="0.4" effort="30" velocity="0.7"/><dynamics damping="0.3" friction="0.9"/>'),
    joint("flange", "fixed", "l2", "tool", "0 0 0.05", "3.14159 0 0"),
)


def fold_reference(q):
    return (origin([0.1, 0.2, 0.3], [0.3, -0.2, 0.1]) @ origin([0, 0, 0.5], [0, 0.4, 0]) @ motion("r", [0, 0, 1], q[0])
            @ origin([0.25, 0, 0], [math.pi / 2, 0, 0]) @ origin([0, 0.1, 0], [0, 0, 0.2])
            @ motion("prismatic", [1, 0, 0], q[1]) @ origin([0, 0, 0.05], [3.14159, 0, 0]))


def test_fixed_joints_fold_into_pre_and_tool():
    r = load_urdf_text(FOLD)
    assert r.convention is Convention.URDF
    assert r.joint_names == ["j1", "j2"]
    assert [j.type for j in r.joints] == [JointType.REVOLUTE, JointType.PRISMATIC]
    assert [j.link_name for j in r.joints] == ["l1", "l2"]
    assert (r.base_link, r.tip_link) == ("world", "tool")
    # fixed joints before a moving joint go into its pre; after the last one into the tool
    pre1 = origin([0.1, 0.2, 0.3], [0.3, -0.2, 0.1]) @ origin([0, 0, 0.5], [0, 0.4, 0])
    pre2 = origin([0.25, 0, 0], [math.pi / 2, 0, 0]) @ origin([0, 0.1, 0], [0, 0, 0.2])
    assert np.allclose(num(r.joints[0].pre), pre1, atol=TOL)
    assert np.allclose(num(r.joints[1].pre), pre2, atol=TOL)
    assert np.allclose(num(r.tool), origin([0, 0, 0.05], [3.14159, 0, 0]), atol=TOL)
    assert r.base == sp.eye(4)
    assert all(j.post == sp.eye(4) for j in r.joints)
    assert r.joints[0].twist == sp.Matrix([0, 0, 0, 0, 0, 1])
    assert r.joints[1].twist == sp.Matrix([1, 0, 0, 0, 0, 0])
    fk = r.function("fk")
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform([-1, -0.2], [1, 0.4])
        assert np.abs(np.array(fk(q)) - fold_reference(q)).max() < TOL


def test_values_are_exact_or_floats():
    r = load_urdf_text(FOLD)
    pre = r.joints[0].pre
    assert all(isinstance(x, (sp.Integer, sp.Float)) or x.is_number for x in pre)
    # a zero origin and an axis along z stay exact integers
    assert r.joints[0].twist.atoms(sp.Float) == set()


def test_limits_and_dynamics():
    r = load_urdf_text(FOLD)
    j1, j2 = r.joints
    assert (j1.lower, j1.upper, j1.velocity_limit, j1.effort_limit) == (-1.0, 1.0, 1.0, 1.0)
    assert (j2.lower, j2.upper, j2.velocity_limit, j2.effort_limit) == (-0.2, 0.4, 0.7, 30.0)
    assert float(j2.viscous) == 0.3 and float(j2.coulomb) == 0.9
    assert j1.viscous == 0 and j1.coulomb == 0
    assert r.lower == [-1.0, -0.2] and r.upper == [1.0, 0.4]


def test_continuous_is_revolute_without_limits():
    text = robot(link("a"), link("b"),
                 joint("spin", "continuous", "a", "b", axis="0 1 0",
                       extra='<limit effort="3" velocity="4"/>'))
    r = load_urdf_text(text)
    (j,) = r.joints
    assert j.type is JointType.REVOLUTE
    assert j.lower is None and j.upper is None
    assert r.lower == [-math.inf] and r.upper == [math.inf]
    assert (j.velocity_limit, j.effort_limit) == (4.0, 3.0)
    assert np.abs(np.array(r.function("fk")([0.7])) - motion("r", [0, 1, 0], 0.7)).max() < TOL


def test_default_axis_is_x():
    r = load_urdf_text(robot(link("a"), link("b"), joint("j", "revolute", "a", "b", extra=LIM)))
    assert r.joints[0].twist == sp.Matrix([0, 0, 0, 1, 0, 0])


def test_non_unit_axis_is_normalised_with_a_warning():
    text = robot(link("a"), link("b"), joint("j", "prismatic", "a", "b", axis="0 3 4", extra=LIM))
    with pytest.warns(SpecWarning, match="joint 'j'.*not unit length"):
        r = load_urdf_text(text)
    v = num(r.joints[0].twist).ravel()
    assert np.allclose(v, [0, 0.6, 0.8, 0, 0, 0], atol=1e-15)


def test_inertial_origin_rpy_is_converted_into_the_link_frame():
    rpy, xyz = [0.3, -0.5, 1.1], [0.01, -0.02, 0.15]
    I_c = np.array([[0.03, 0.001, -0.002], [0.001, 0.04, 0.003], [-0.002, 0.003, 0.02]])
    inertial = (f'<inertial><origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>'
                '<mass value="2.5"/><inertia ixx="0.03" ixy="0.001" ixz="-0.002" iyy="0.04" iyz="0.003" izz="0.02"/>'
                '</inertial>')
    r = load_urdf_text(robot(link("a"), link("b", inertial), joint("j", "revolute", "a", "b", axis="0 0 1", extra=LIM)))
    L = r.joints[0].link
    R = origin([0, 0, 0], rpy)[:3, :3]
    assert float(L.mass) == 2.5
    assert np.allclose(num(L.com).ravel(), xyz, atol=1e-15)
    assert np.abs(num(L.inertia) - R @ I_c @ R.T).max() < TOL
    assert np.abs(num(L.inertia) - num(L.inertia).T).max() == 0.0


def test_fixed_links_below_the_tip_belong_to_the_moving_link_unless_dropped():
    # point masses: b (1 kg at origin of b), c fixed to b at x = 1 (3 kg), d fixed below the tip c
    pm = '<inertial><mass value="{}"/><inertia ixx="0" iyy="0" izz="0"/></inertial>'
    text = robot(link("a", pm.format(50)), link("b", pm.format(1)), link("c", pm.format(3)), link("d", pm.format(7)),
                 joint("j", "revolute", "a", "b", axis="0 0 1", extra=LIM),
                 joint("bc", "fixed", "b", "c", "1 0 0"), joint("cd", "fixed", "c", "d", "0 5 0"))
    r = load_urdf_text(text, tip="c", drop_below_tip=True)
    L = r.joints[0].link
    assert float(L.mass) == 4.0                                    # a is the fixed base, d is dropped
    assert np.allclose(num(L.com).ravel(), [0.75, 0, 0], atol=1e-15)
    # parallel axis: 1 kg at 0.75 m and 3 kg at 0.25 m from the COM, about y and z
    assert np.allclose(num(L.inertia), np.diag([0, 0.75, 0.75]), atol=1e-15)
    assert any("drop-below-tip" in note for note in r.notes)
    for tip in ("c", "d"):                                         # the whole robot: d counts
        assert float(load_urdf_text(text, tip=tip).joints[0].link.mass) == 11.0
    assert load_urdf_text(text, tip="c").notes == []
    # every link is a named frame: the pose of d is reachable from a robot whose tip is c
    T = np.array(load_urdf_text(text, tip="c").function("fk", link="d")([0.4]))
    assert np.allclose(T, motion("r", [0, 0, 1], 0.4) @ origin([1, 5, 0], [0, 0, 0]), atol=TOL)


def test_base_and_tip_choose_the_chain():
    r = load_urdf_text(FOLD, base="l1b", tip="l2")
    assert r.joint_names == ["j2"] and (r.base_link, r.tip_link) == ("l1b", "l2")
    assert np.allclose(num(r.joints[0].pre), origin([0, 0.1, 0], [0, 0, 0.2]), atol=TOL)
    assert r.tool == sp.eye(4)


def test_name_and_source():
    r = load_urdf_text(robot(link("a"), link("b"), joint("j", "revolute", "a", "b", extra=LIM), name="my-arm 2.0"))
    assert r.name == "my_arm_2_0"
    assert sanitize_name("7dof") == "robot_7dof" and sanitize_name("", "x.y") == "x_y"
    assert sanitize_name("__my--arm__") == "my_arm"
    a, b = load_urdf_text(FOLD), load_urdf_text(FOLD, tip="l2")
    assert FOLD in a.source and "tips=tool" in a.source and "tips=l2" in b.source
    assert a.spec_hash != b.spec_hash
    assert a.gravity == sp.Matrix([0, 0, -sp.Float(9.81)])


# ------------------------------------------------------------------ errors

TREE = robot(link("root"), link("arm"), link("left"), link("right"),
             joint("j0", "revolute", "root", "arm", axis="0 0 1", extra=LIM),
             joint("jl", "revolute", "arm", "left", axis="0 1 0", extra=LIM),
             joint("jr", "fixed", "arm", "right"))


REV_AB = joint("j", "revolute", "a", "b", extra=LIM)


def error(text, **kw):
    with pytest.raises(SpecError) as exc:
        load_urdf_text(text, origin="bot.urdf", **kw)
    return str(exc.value)


def test_several_leaves_are_several_tips_and_side_branches_are_locked():
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # nothing is left out with a warning any more
        whole = load_urdf_text(TREE)
        right = load_urdf_text(TREE, tip="right")
    assert whole.tips == ["left", "right"] and whole.joint_names == ["j0", "jl"]
    with pytest.raises(ValueError, match="2 tips.*left, right"):
        whole.function("fk")
    assert load_urdf_text(TREE, tip="left").n == 2
    # the moving branch to 'left' is locked at 0 (within its limits) and named in the notes
    assert right.n == 1 and right.notes == ["locked at 0 (clipped into the limits), off the chains to the tips: jl = 0"]
    assert load_urdf_text(TREE, tip=["left", "right"]).tips == ["left", "right"]
    assert load_urdf_text(TREE, tip="right,left").tips == ["right", "left"]


def test_locks_fold_the_branch_at_their_value():
    """A lock at 0.5 rad: the locked link's frame turns with it; out of range and unknown names are errors."""
    right = load_urdf_text(TREE, tip="right", lock={"jl": 0.5})
    assert right.notes == ["locked by --lock: jl = 0.5"]
    T = np.array(right.function("fk", link="left")([0.3]))
    assert np.allclose(T, motion("r", [0, 0, 1], 0.3) @ motion("r", [0, 1, 0], 0.5), atol=TOL)
    assert "outside the joint's limits [-1, 1]" in error(TREE, tip="right", lock={"jl": 1.5})
    assert "no joint 'nope'" in error(TREE, tip="right", lock={"nope": 0})
    assert "only revolute" in error(TREE, tip="left", lock={"jr": 0})
    # a lock on a joint of the chain is Pinocchio's reduced model too: nothing left is an error
    assert "no revolute" in error(TREE, tip="left", lock={"j0": 0.1, "jl": 0.2})


def test_unknown_links_list_valid_names():
    msg = error(TREE, tip="hand")
    assert "'hand'" in msg and "'root'" in msg and "'left'" in msg
    assert "'palm'" in error(TREE, base="palm")
    msg = error(robot(link("a"), link("b"), joint("j", "fixed", "a", "ghost")))
    assert "joint 'j'" in msg and "'ghost'" in msg and "'a'" in msg


def test_tip_not_below_base():
    assert "not below" in error(TREE, base="left", tip="right")


def test_loops():
    two_parents = robot(link("a"), link("b"), link("c"),
                        joint("ab", "revolute", "a", "b", extra=LIM), joint("ac", "revolute", "a", "c", extra=LIM),
                        joint("bc", "revolute", "b", "c", extra=LIM))
    msg = error(two_parents)
    assert "loop" in msg and "'c'" in msg and "'ac'" in msg and "'bc'" in msg
    cycle = robot(link("a"), link("b"), link("c"),
                  joint("ab", "revolute", "a", "b", extra=LIM), joint("bc", "revolute", "b", "c", extra=LIM),
                  joint("cb", "revolute", "c", "b", extra=LIM))
    assert "loop" in error(cycle)
    ring = robot(link("a"), link("b"), joint("ab", "revolute", "a", "b", extra=LIM),
                 joint("ba", "revolute", "b", "a", extra=LIM))
    assert "loop" in error(ring)


@pytest.mark.parametrize("jtype, nq, nv", [("floating", 7, 6), ("planar", 4, 3)])
def test_floating_and_planar_are_modelled(jtype, nq, nv):
    """tests/test_floating_*.py check them against Pinocchio."""
    r = load_urdf_text(robot(link("a"), link("b"), joint("free", jtype, "a", "b")))
    assert (r.nq, r.nv) == (nq, nv) and r.joints[0].type.value == {"floating": "free"}.get(jtype, jtype)


def test_unknown_joint_type():
    msg = error(robot(link("a"), link("b"), joint("j", "ball", "a", "b")))
    assert "joint 'j'" in msg and "'ball'" in msg


MIMIC = robot(link("a"), link("b"), link("c"), link("d"),
              joint("j1", "revolute", "a", "b", axis="0 0 1", extra=LIM),
              joint("j2", "revolute", "b", "c", axis="0 0 1", extra=LIM + '<mimic joint="j1" multiplier="2" offset="0.1"/>'),
              joint("j3", "revolute", "b", "d", axis="0 0 1", extra=LIM))


def test_mimic_joints_follow_their_master():
    on = load_urdf_text(MIMIC, tip="c")               # j2 on the chain: not a coordinate
    assert on.joint_names == ["j1"] and [j.name for j in on.joints] == ["j1", "j2"]
    m = on.joints[1].mimic
    assert (m.master, float(m.multiplier), float(m.offset)) == (0, 2.0, 0.1)
    T = np.array(on.function("fk")([0.3]))
    assert np.allclose(T, motion("r", [0, 0, 1], 0.3) @ motion("r", [0, 0, 1], 0.7), atol=TOL)
    # off the chain, with its master a coordinate, it still moves with it (its mass is the robot's)
    off = load_urdf_text(MIMIC, tip="d")
    assert off.joint_names == ["j1", "j3"] and off.joints[1].mimic is not None
    # with its master locked, it is locked too: at 2 * 0.2 + 0.1
    locked = load_urdf_text(MIMIC, tip="d", lock={"j1": 0.2})
    assert locked.joint_names == ["j3"] and "j2 = 0.5" in " ".join(locked.notes)
    assert "lock 'j1' instead" in error(MIMIC, tip="d", lock={"j2": 0.2})


@pytest.mark.parametrize("mimics, word", [
    ({"j2": "j3", "j3": "j2"}, "cycle: j2 -> j3 -> j2"),
    ({"j2": "j2"}, "cycle"),
    ({"j2": "ghost"}, "no such joint"),
])
def test_bad_mimic(mimics, word):
    items = [link("a"), link("b"), link("c"), link("d")]
    for name, parent, child in (("j1", "a", "b"), ("j2", "b", "c"), ("j3", "c", "d")):
        extra = LIM + (f'<mimic joint="{mimics[name]}"/>' if name in mimics else "")
        items.append(joint(name, "revolute", parent, child, axis="0 0 1", extra=extra))
    assert word in error(robot(*items))


def test_zero_axis():
    msg = error(robot(link("a"), link("b"), joint("j", "revolute", "a", "b", axis="0 0 0", extra=LIM)))
    assert "joint 'j'" in msg and "zero axis" in msg


@pytest.mark.parametrize("text, words", [
    ('<robot name="x"><link name="a"></robot>', ["malformed XML", "line 1"]),
    ("", ["malformed XML"]),
    ("not xml at all", ["malformed XML"]),
    ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="&a;"/>', ["DOCTYPE"]),
    ('<sdf version="1.6"><model/></sdf>', ["<sdf>", "<robot>"]),
    (robot(link("a"), link("b"), joint("j", "revolute", "a", "b", xyz="1 2", extra=LIM)), ["joint 'j'", "xyz"]),
    (robot(link("a"), link("b"), joint("j", "revolute", "a", "b", rpy="0 0 nan", extra=LIM)), ["joint 'j'", "finite"]),
    (robot(link("a"), link("b"), joint("j", "revolute", "a", "b", axis="0 0 z", extra=LIM)), ["joint 'j'", "axis"]),
    (robot(link("a"), link("b", '<inertial><mass value="-1"/></inertial>'), REV_AB), ["link 'b'", "negative mass"]),
    (robot(link("a"), link("b", '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="2" ixz="0" iyz="0"/>'
                                '</inertial>'), REV_AB), ["link 'b'", "not positive semi-definite"]),
    (robot(link("a"), link("b", '<inertial><inertia ixx="1"/></inertial>'), REV_AB), ["link 'b'", "mass"]),
    (robot(link("a"), link("b"), joint("j", "revolute", "a", "b", extra='<limit lower="1" upper="-1"/>')),
     ["joint 'j'", "lower"]),
    (robot(link("a"), link("b"), joint("j", "fixed", "a", "b")), ["no revolute"]),
    (robot(link("a"), link("a")), ["link 'a'", "twice"]),
    (robot(link("a"), link("b"), link("c"), joint("j", "fixed", "a", "b"), joint("j", "fixed", "b", "c")),
     ["joint 'j'", "twice"]),
    (robot(link("a"), link("b"), '<joint name="j" type="revolute"><child link="b"/></joint>'), ["joint 'j'", "parent"]),
    (robot(link("a"), link("b"), joint("j", "revolute", "a", "b", extra=LIM), link("c")), ["several root links"]),
])
def test_bad_urdf_messages(text, words):
    msg = error(text)
    for w in words:
        assert w in msg, (w, msg)


def test_billion_laughs_is_refused_quickly():
    lol = '<!DOCTYPE lolz [<!ENTITY lol "lol">' + "".join(
        f'<!ENTITY lol{i} "{"&lol%s;" % ("" if i == 1 else i - 1) * 10}">' for i in range(1, 10)) + "]>"
    assert "DOCTYPE" in error(f'<?xml version="1.0"?>{lol}<robot name="&lol9;"/>')


# ------------------------------------------------------------------ through the CLI


def run_cli(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("text, q, extra, word", [
    (TREE, "0,0", [], "2 tips"),
    (TREE, "0", ["--tip", "right", "--lock", "jl=2"], "outside"),
    (TREE, "0", ["--tip", "right", "--lock", "nope=0"], "nope"),
    (TREE, "0", ["--tip", "left", "--base", "right"], "not below"),
    (robot(link("a"), link("b"), link("c"), joint("ab", "revolute", "a", "b", extra=LIM),
           joint("ac", "revolute", "a", "c", extra=LIM), joint("bc", "revolute", "b", "c", extra=LIM)),
     "0", [], "loop"),
    ('<robot name="x"><link name="a"></robot>', "0", [], "malformed XML"),
    (robot(link("a"), link("b"), joint("j", "revolute", "a", "b", axis="0 0 0", extra=LIM)), "0", [], "zero axis"),
    (robot(link("a"), link("b"), joint("free", "floating", "a", "b")), "0", [], "nq = 7"),
    (robot(link("a"), link("b"), joint("free", "floating", "a", "b")), "0,0,0,0,0,0,2", [], "norm 2"),
    (TREE, "0,0", ["--tip", "nowhere"], "nowhere"),
    (TREE, "0,0,0", ["--tip", "left"], "--q"),
])
def test_cli_errors_are_one_line(tmp_path, capsys, text, q, extra, word):
    path = tmp_path / "bot.urdf"
    path.write_text(text)
    rc, out, err = run_cli(capsys, ["eval", str(path), "fk", "--q", q, *extra])
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2
    assert out == ""
    assert len(lines) == 1 and lines[0].startswith("error:") and word in lines[0], err
    assert "Traceback" not in err and "internal error" not in err


def test_cli_eval_urdf_fk(tmp_path, capsys):
    path = tmp_path / "fold.urdf"
    path.write_text(FOLD)
    rc, out, err = run_cli(capsys, ["eval", str(path), "fk", "--q", "0.3,0.1", "--json"])
    assert rc == 0, err
    data = json.loads(out)
    assert data["robot"] == "test_bot" and data["quantity"] == "fk"
    assert np.abs(np.array(data["value"]) - fold_reference([0.3, 0.1])).max() < TOL
    rc, out, err = run_cli(capsys, ["eval", str(path), "jacobian", "--q", "0.1", "--base", "l1b", "--json"])
    assert rc == 0, err
    J = np.array(json.loads(out)["value"]).reshape(6, -1)
    assert J.shape == (6, 1)
    # prismatic joint along x of its frame: base-frame Jacobian column is that axis, no rotation
    assert np.allclose(J[:, 0], np.r_[origin([0, 0.1, 0], [0, 0, 0.2])[:3, 0], 0, 0, 0], atol=TOL)


def test_default_xml_namespace_is_accepted():
    text = """<?xml version="1.0"?>
<robot name="ns" xmlns="http://www.ros.org" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="base"/><link name="l1"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""
    from symkin.io.urdf import load_urdf_text
    r = load_urdf_text(text)
    assert r.n == 1 and r.joint_names == ["j1"] and r.upper == [1.0]


# ------------------------------------------------------------------ the origin without matrix bookkeeping


def test_an_origin_is_the_same_sympy_matrix_as_lie_xyz_rpy_entry_for_entry():
    """The loader's direct ``<origin>`` transform (no intermediate SymPy matrices) is exactly the generic
    ``lie.xyz_rpy`` with the SymPy engine: the same expression tree (srepr) for zeros, integers, angles
    of a quarter turn and seeded random angles (a model loads identically, only faster)."""
    import random
    from symkin import lie
    from symkin.engines import SYMPY
    from symkin.io.small_matrices import xyz_rpy_numbers
    from symkin.sympy_helpers import number
    rng = random.Random(22)
    special = [0, 0.0, 1, -1, 2, 0.5, 1.5707963, -1.5707963267948966, 3.141592653589793, 1e-9]
    for _ in range(60):
        pick = lambda p: rng.choice(special) if rng.random() < p else rng.uniform(-4, 4)   # noqa: E731
        xyz, rpy = [number(pick(0.5)) for _ in range(3)], [number(pick(0.6)) for _ in range(3)]
        assert sp.srepr(xyz_rpy_numbers(xyz, rpy)) == sp.srepr(lie.xyz_rpy(xyz, rpy, SYMPY)), (xyz, rpy)


def test_combining_numeric_inertials_gives_the_same_sympy_numbers_as_matrix_arithmetic():
    """Two numeric inertials joined (what a fixed joint folds into its body) are exactly the SymPy
    ``Matrix`` formulas (parallel axes, written here with SymPy's matrices): same srepr, zero masses
    included."""
    import random
    from symkin.io.small_matrices import xyz_rpy_numbers
    from symkin.io.spec import combine_inertials
    from symkin.model import Inertial
    from symkin.sympy_helpers import number
    rng = random.Random(7)
    pick = lambda: number(rng.choice([0, 1, 0.25, rng.uniform(-1, 1)]))      # noqa: E731

    def inertial():
        L = sp.Matrix(3, 3, [pick() for _ in range(9)])
        return Inertial(number(rng.choice([0, 2, rng.uniform(0, 3)])), sp.Matrix([pick() for _ in range(3)]),
                        L * L.T)
    for _ in range(25):
        a, b = inertial(), inertial()
        T = xyz_rpy_numbers([pick() for _ in range(3)], [number(rng.choice([0, rng.uniform(-3, 3)])) for _ in range(3)])
        R, p = T[0:3, 0:3], T[0:3, 3:4]
        cb, Ib, m = R * b.com + p, R * b.inertia * R.T, a.mass + b.mass
        if m == 0:
            ref = Inertial(sp.Integer(0), sp.zeros(3, 1), a.inertia + Ib)
        else:
            c = (a.mass * a.com + b.mass * cb) / m
            shift = lambda mass, d: mass * ((d.T * d)[0, 0] * sp.eye(3) - d * d.T)   # noqa: E731
            ref = Inertial(m, c, a.inertia + shift(a.mass, a.com - c) + Ib + shift(b.mass, cb - c))
        got = combine_inertials(a, b, T)
        assert [sp.srepr(x) for x in (got.mass, got.com, got.inertia)] == \
            [sp.srepr(x) for x in (ref.mass, ref.com, ref.inertia)]
