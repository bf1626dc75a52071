"""Floating-base robots against Pinocchio (``JointModelFreeFlyer``) on example-robot-data's files:
solo12, anymal (b and c), bolt, go1, talos (full, grippers locked), a Panda on a free base, TIAGo's mobile
base on a free base (continuous wheels; antennas whose inertia is not physical alone) and the Hector
quadrotor (one body, no joint: the free-flyer alone).

Every quantity at seeded random configurations (unit quaternions, joints within their limits),
relative error ``|a - b| / max(1, |b|)`` below 1e-9: ``M`` (crba), ``h`` and ``g``, ``tau`` (rnea),
``qdd`` (aba), the RNEA/ABA derivatives in the tangent space (computeRNEADerivatives /
computeABADerivatives), ``com``, ``jacobian_com``, ``Ag`` (ccrba), ``dAg_v``
(computeCentroidalMomentumTimeVariation at a = 0), frame poses and Jacobians in the three frames
(LOCAL_WORLD_ALIGNED, WORLD, LOCAL) and their time variation, ``integrate`` and ``difference``.
The functions of a robot are built once per module (the fixture); talos checks a few of them.
"""
from __future__ import annotations

import numpy as np
import pytest

import symkin
from robot_data import robots_dir

pin = pytest.importorskip("pinocchio")

TOL = 1e-9
STATES = 2

# (id, urdf, symkin options, Pinocchio joints to lock, frames, quantities)
ALL = ("M", "g", "h", "C", "tau", "qdd", "qdd_aba", "rnea_derivatives", "aba_derivatives", "com", "jacobian_com",
       "Ag", "dAg_v", "frames", "jacobian_dot", "integrate", "difference")
ROBOTS = {
    "solo12": ("solo_description/robots/solo12.urdf", {}, [], ["FL_FOOT", "HR_FOOT", "base_link"],
               tuple(k for k in ALL if k != "aba_derivatives")),
    "anymal_b": ("anymal_b_simple_description/robots/anymal.urdf", {}, [], ["LF_FOOT", "RH_FOOT"],
                 ("M", "h", "tau", "qdd", "com", "Ag", "dAg_v", "frames")),
    "anymal_c": ("anymal_c_simple_description/urdf/anymal.urdf", {}, [], ["LF_FOOT"],
                 ("M", "tau", "Ag", "frames")),
    "bolt": ("bolt_description/robots/bolt.urdf", {}, [], ["FL_FOOT", "FR_FOOT"],
             ("M", "g", "tau", "qdd", "rnea_derivatives", "aba_derivatives", "com", "jacobian_com", "Ag", "dAg_v",
              "frames", "jacobian_dot")),
    "go1": ("go1_description/urdf/go1.urdf", {}, [], ["FL_foot", "RR_foot"], ("M", "tau", "qdd", "Ag", "frames")),
    "panda": ("panda_description/urdf/panda.urdf", {"lock": {"panda_finger_joint1": 0.0}},
              ["panda_finger_joint1", "panda_finger_joint2"], ["panda_link8", "panda_hand"],
              ("M", "g", "h", "tau", "qdd", "rnea_derivatives", "com", "jacobian_com", "Ag", "dAg_v", "frames",
               "jacobian_dot", "integrate")),
    # the mobile base on a free-flyer: its antennas' inertias (1e-6 kg, not positive semi-definite alone) count
    # through the base body's; continuous wheels (cos, sin in Pinocchio)
    "tiago": ("tiago_description/robots/tiago_no_hand.urdf", {}, [], ["base_link", "arm_tool_link"],
              ("M", "g", "h", "tau", "qdd", "Ag", "frames")),
    # one rigid body and no joint (a quadrotor): the free-flyer alone
    "hector": ("hector_description/robots/quadrotor_base.urdf", {}, [], ["base_link"], ALL),
    "talos": ("talos_data/robots/talos_full_v2.urdf",
              {"lock": {"gripper_left_joint": 0.0, "gripper_right_joint": 0.0}}, ["gripper_"],
              ["left_sole_link", "gripper_right_base_link"], ("M", "tau", "com", "Ag", "frames")),
}


def relerr(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


_LOADED = {}


def _loaded(key, path):
    """symkin's robot and Pinocchio's model of ``ROBOTS[key]``, loaded once per module (the tests that
    only read them share them with the fixture's; each :class:`Pair` has its own data and rng)."""
    if key not in _LOADED:
        _, opts, locked, _, _ = ROBOTS[key]
        robot = symkin.load(path, floating_base=True, **opts)
        model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        if locked:
            ids = [model.getJointId(n) for n in model.names if any(n.startswith(p) for p in locked)]
            model = pin.buildReducedModel(model, ids, pin.neutral(model))
        model.gravity.linear = np.array(robot.gravity, dtype=float).ravel()
        _LOADED[key] = robot, model
    return _LOADED[key]


class Pair:
    """symkin's robot and Pinocchio's model of one file, with the map between their coordinates."""

    def __init__(self, key):
        rel, _, _, self.frames, self.quantities = ROBOTS[key]
        d = robots_dir()
        if d is None or not (d / rel).is_file():
            pytest.skip(f"example-robot-data does not ship {rel}")
        self.robot, model = _loaded(key, str(d / rel))
        self.model, self.data = model, model.createData()
        r = self.robot
        assert (r.nq, r.nv) == (model.nq, model.nv) or any(model.joints[i].nq == 2 for i in range(model.njoints))
        # symkin's q entry -> Pinocchio's, velocity entry -> Pinocchio's
        self.vmap, self.qspec = [], []
        for j in r.coordinates:
            jm = model.joints[model.getJointId(j.name)]
            assert jm.nv == j.nv, j.name
            self.vmap += list(range(jm.idx_v, jm.idx_v + jm.nv))
            self.qspec.append((j, jm))
        assert sorted(self.vmap) == list(range(model.nv))
        self.rng = np.random.default_rng(7)

    def q_pin(self, q):
        qp, k = pin.neutral(self.model), 0
        for j, jm in self.qspec:
            if jm.nq == 2 and j.nq == 1:
                qp[jm.idx_q:jm.idx_q + 2] = [np.cos(q[k]), np.sin(q[k])]
            else:
                qp[jm.idx_q:jm.idx_q + jm.nq] = q[k:k + j.nq]
            k += j.nq
        return qp

    def v_pin(self, v):
        out = np.zeros(self.model.nv)
        out[self.vmap] = v
        return out

    def states(self):
        for _ in range(STATES):
            q = self.robot.random_configuration(self.rng)
            yield q, self.q_pin(q), *self.rng.uniform(-2, 2, (3, self.robot.nv))


@pytest.fixture(scope="module", params=list(ROBOTS))
def pair(request):
    return Pair(request.param)


def sym(M):
    return np.triu(M) + np.triu(M, 1).T


def test_against_pinocchio(pair, tmp_path):
    r, model, data = pair.robot, pair.model, pair.data
    Q = set(pair.quantities)
    sel = np.ix_(pair.vmap, pair.vmap)
    vp = pair.v_pin
    f = {}
    for name in ("M", "g", "C", "com", "jacobian_com", "Ag", "dAg_v", "integrate", "difference"):
        if name in Q:
            f[name] = r.numeric(name)
    for name in ("tau", "qdd"):
        if name in Q or "h" in Q:
            f[name] = r.numeric(name, friction=False)
    if "qdd_aba" in Q:
        f["qdd_aba"] = r.numeric("qdd", friction=False, method="aba")
    c_aba = None
    if "aba_derivatives" in Q:
        # without friction in the file, friction=True (what an export compiles) is Pinocchio's model too
        assert not any(j.has_friction for j in r.joints)
        c_aba = generated_c_aba_derivatives(r, tmp_path)
    err = {}

    def check(key, a, b):
        err[key] = max(err.get(key, 0.0), relerr(a, b))
    for q, qp, v, a, tau in pair.states():
        if "M" in Q:
            check("M", f["M"](q), sym(pin.crba(model, data, qp))[sel])
        if "g" in Q:
            check("g", f["g"](q), pin.computeGeneralizedGravity(model, data, qp)[pair.vmap])
        if "h" in Q:
            check("h", f["tau"](q, v, 0 * v), pin.nonLinearEffects(model, data, qp, vp(v))[pair.vmap])
        if "C" in Q:
            Cp = pin.computeCoriolisMatrix(model, data, qp, vp(v))[sel]
            check("C", f["C"](q, v), Cp)
        if "tau" in Q:
            check("tau", f["tau"](q, v, a), pin.rnea(model, data, qp, vp(v), vp(a))[pair.vmap])
        if "qdd" in Q:
            check("qdd", f["qdd"](q, v, tau), pin.aba(model, data, qp, vp(v), vp(tau))[pair.vmap])
        if "qdd_aba" in Q:
            check("qdd_aba", f["qdd_aba"](q, v, tau), pin.aba(model, data, qp, vp(v), vp(tau))[pair.vmap])
        if "rnea_derivatives" in Q:
            dq, dv, dM = (np.array(x) for x in r.function("rnea_derivatives", friction=False)(q, v, a))
            pq, pv, pM = pin.computeRNEADerivatives(model, data, qp, vp(v), vp(a))
            check("dtau_dq", dq, pq[sel])
            check("dtau_dv", dv, pv[sel])
            check("dtau_da", dM, sym(pM)[sel])
        if "aba_derivatives" in Q:
            dq, dv, Mi = (np.array(x) for x in r.function("aba_derivatives", friction=True)(q, v, tau))
            pin.computeABADerivatives(model, data, qp, vp(v), vp(tau))
            check("dqdd_dq", dq, data.ddq_dq[sel])
            check("dqdd_dv", dv, data.ddq_dv[sel])
            check("Minv", Mi, sym(data.Minv)[sel])
            if c_aba is not None:            # the generated C: its own products -Minv X
                cq, cv, cMi = c_aba(q, v, tau)
                check("C dqdd_dq", cq, data.ddq_dq[sel])
                check("C dqdd_dv", cv, data.ddq_dv[sel])
                check("C Minv", cMi, sym(data.Minv)[sel])
        if "com" in Q:
            check("com", f["com"](q), pin.centerOfMass(model, data, qp))
        if "jacobian_com" in Q:
            check("jacobian_com", f["jacobian_com"](q), pin.jacobianCenterOfMass(model, data, qp)[:, pair.vmap])
        if "Ag" in Q:
            pin.ccrba(model, data, qp, vp(v))
            check("Ag", f["Ag"](q), data.Ag[:, pair.vmap])
        if "dAg_v" in Q:
            pin.computeCentroidalMomentumTimeVariation(model, data, qp, vp(v), np.zeros(model.nv))
            check("dAg_v", f["dAg_v"](q, v), data.dhg.vector)
        if "frames" in Q or "jacobian_dot" in Q:
            pin.computeJointJacobiansTimeVariation(model, data, qp, vp(v))
            pin.computeJointJacobians(model, data, qp)
            pin.updateFramePlacements(model, data)
            for fr in pair.frames:
                fid = model.getFrameId(fr)
                check("fk", r.numeric("fk", link=fr)(q), data.oMf[fid].homogeneous)
                for name, rf in (("base", pin.LOCAL_WORLD_ALIGNED), ("space", pin.WORLD), ("body", pin.LOCAL)):
                    J = pin.getFrameJacobian(model, data, fid, rf)[:, pair.vmap]
                    check(f"J {name}", r.numeric("jacobian", frame=name, link=fr)(q), J)
                    if "jacobian_dot" in Q:
                        dJ = pin.getFrameJacobianTimeVariation(model, data, fid, rf)[:, pair.vmap]
                        check(f"Jdot {name}", r.numeric("jacobian_dot", frame=name, link=fr)(q, v), dJ)
                if "jacobian_dot" in Q:     # J_dot v: the classical acceleration of the frame at zero a
                    pin.forwardKinematics(model, data, qp, vp(v), np.zeros(model.nv))
                    acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
                    check("frame_bias", r.numeric("frame_bias", link=fr)(q, v), acc)
        if "integrate" in Q:
            check("integrate", f["integrate"](q, v), pin.integrate(model, qp, vp(v)))
            check("integrate (robot)", r.integrate(q, v), pin.integrate(model, qp, vp(v)))
        if "difference" in Q:
            q1 = r.random_configuration(pair.rng)
            check("difference", f["difference"](q, q1), pin.difference(model, qp, pair.q_pin(q1))[pair.vmap])
            check("difference (robot)", r.difference(q, q1), pin.difference(model, qp, pair.q_pin(q1))[pair.vmap])
    bad = {k: e for k, e in err.items() if not e < TOL}
    assert not bad, bad
    expected = {"rnea_derivatives": "dtau_dq", "aba_derivatives": "dqdd_dq", "frames": "J body", "h": "h"}
    assert {expected.get(k, k) for k in Q if k != "qdd_aba"} <= set(err) | {"jacobian_dot"}
    assert "jacobian_dot" not in Q or "frame_bias" in err


def test_configuration_space_solo():
    """nq/nv, the neutral configuration and the Lie-group identities on solo12."""
    pair = Pair("solo12")
    r, model = pair.robot, pair.model
    assert (r.nq, r.nv, r.n) == (19, 18, 18)
    assert np.allclose(r.neutral(), pin.neutral(model))
    rng = np.random.default_rng(3)
    for _ in range(5):
        q0, q1 = r.random_configuration(rng), r.random_configuration(rng)
        assert abs(np.linalg.norm(q0[3:7]) - 1) < 1e-12
        v = r.difference(q0, q1)
        back = r.integrate(q0, v)
        # the same pose (a quaternion and its negative are one rotation)
        assert np.allclose(back[:3], q1[:3], atol=1e-12)
        assert min(np.abs(back[3:7] - q1[3:7]).max(), np.abs(back[3:7] + q1[3:7]).max()) < 1e-12
        assert np.allclose(back[7:], q1[7:], atol=1e-12)
        assert np.allclose(r.difference(q0, q0), 0, atol=1e-12)
    with pytest.raises(ValueError, match="nq = 19"):
        r.integrate(np.zeros(18), np.zeros(18))
    with pytest.raises(ValueError, match="nv = 18"):
        r.integrate(r.neutral(), np.zeros(19))


def test_floating_notes_and_names():
    pair = Pair("solo12")
    r = pair.robot
    assert r.floating and r.joint_names[0] == "root_joint"
    assert r.joint_names[1:] == [pair.model.names[i] for i in range(2, pair.model.njoints)]
    assert any("floating base" in n for n in r.notes)



def generated_c_aba_derivatives(robot, folder):
    """The generated C's ``NAME_aba_derivatives`` of ``robot`` (``NAME.c`` alone, compiled at -O0) as a
    callable ``(q, v, tau) -> (dqdd_dq, dqdd_dv, Minv)``: the CasADi parts dtau/dq, dtau/dv and Minv, then the
    two products -Minv X in the C loop of templates/c_source.c.j2 (None without a C compiler)."""
    import ctypes
    import subprocess
    from symkin.codegen.export import render_files
    from symkin.toolchain import find_compiler
    cc = find_compiler()
    if cc is None:
        return None
    name = "aba_c"
    files = render_files(robot, targets=["c"], functions=["aba_derivatives"], name=name)
    assert f"{name}_minus_minv_times_(" in files[f"{name}.c"]           # the C loop computes the products
    for f in (f"{name}.c", f"{name}.h"):
        (folder / f).write_text(files[f])
    subprocess.run([cc, "-O0", "-shared", "-fPIC", f"{name}.c", "-o", "lib.so", "-lm"], cwd=folder, check=True)
    fn = getattr(ctypes.CDLL(str(folder / "lib.so")), f"{name}_aba_derivatives")
    P = ctypes.POINTER(ctypes.c_double)
    n = robot.nv

    def call(q, v, tau):
        outs = [np.full((n, n), np.nan) for _ in range(3)]
        args = [np.ascontiguousarray(x, dtype=float) for x in (q, v, tau)]
        assert fn(*[a.ctypes.data_as(P) for a in args], *[o.ctypes.data_as(P) for o in outs]) == 0
        return outs
    return call
