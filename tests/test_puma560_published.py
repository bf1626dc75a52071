"""The built-in puma560 against the numbers the Robotics Toolbox publishes for its ``p560`` model.

symkin's ``puma560`` has exactly the parameters of Corke's ``mdl_puma560`` (MATLAB) and
``roboticstoolbox.models.DH.Puma560`` (Python): the kinematic and dynamic values of Corke &
Armstrong-Hélouvry, "A search for consensus among model parameters reported for the PUMA 560
robot", ICRA 1994 (link masses and inertias after Armstrong, Khatib & Burdick 1986), the motor
inertias Jm and gear ratios G, motor-side viscous B and asymmetric Coulomb Tc. One difference,
kinematic only: the Python model puts frame 0 on the mounting surface, ``d1 = 26.45 in =
0.67183 m`` below the shoulder (its docstring: "this model includes the pedestal"); symkin and the
MATLAB model have ``d1 = 0``. A translation of the base along the gravity axis changes no torque and
no Jacobian column (they depend on differences of frame origins), so only the pose's z differs.

Every expected number below is copied from a publication of the toolbox, to the digits it prints,
never from running symkin; the tolerance of each check is half a unit of the last printed digit:

* robotics-toolbox-python ``docs/notebooks/icra2021.ipynb`` (the ICRA 2021 tutorial notebook,
  stored outputs, NumPy's 9 significant digits): ``fkine(q)``, ``jacob0(qn)``, ``jacobe(qn)``,
  ``jacob0(qr)``, ``manipulability(qn)`` (Yoshikawa, Asada, translational), ``rne(qn, 0, 0)``,
  ``inertia(qn)``, ``coriolis(qn, 0.1)``, ``gravload(qn)``;
* robotics-toolbox-python ``docs/notebooks/kinematics.ipynb``: ``fkine(qn)``;
* robotics-toolbox-python ``tests/test_DHRobot.py`` (4 decimals): ``rne`` with velocity,
  acceleration, friction, zero gravity and an end-effector wrench, ``inertia_x(qn)``;
* robotics-toolbox-matlab ``unit_test/SerialLinkTest.m`` (4 decimals) at ``[0 pi/4 -pi 1 pi/4 0]``
  and ``[0 pi/2 -pi 1 pi/2 0]``: ``gravload``, ``inertia``, ``coriolis``, ``cinertia``,
  ``itorque``, ``rne`` (with friction) and ``accel``.

(``gravload``, ``inertia``, ``coriolis``, ``itorque`` and ``accel`` of ``test_DHRobot.py`` at ``qn``
are checked in tests/test_builtin_robots.py.) The toolbox's conventions, read from its source:
``rne`` and ``accel`` include the joint friction (``B G² q̇ + |G| Tc±``, as symkin's spec),
``fext`` is the wrench the end effector exerts, in the end-effector frame (so ``τ = g + J_eᵀ
fext``), ``inertia_x``/``cinertia`` are ``(J M⁻¹ Jᵀ)⁻¹`` with the base-frame Jacobian, and Asada's
measure is ``min eig / max eig`` of ``J⁻ᵀ M J⁻¹``.

Armstrong, Khatib & Burdick's own tables (their "I" and "g" constants) are of their measured
arm with their own motor inertias and frames, not of this consensus parameter set, so they are not
compared here.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import symkin

PI = math.pi
QN = np.array([0, PI / 4, PI, 0, PI / 4, 0])          # p560.qn, "nominal table-top picking pose"
QR = np.array([0, PI / 2, -PI / 2, 0, 0, 0])          # p560.qr, "ready", arm up
PEDESTAL = 26.45 * 0.0254                             # the Python model's d1 (frame 0 on the mount)


def _decimals(printed: str) -> float:
    """Half a unit in the last printed place of ``printed`` (``"0.1006"`` -> 5e-5)."""
    mantissa, _, exponent = printed.lower().partition("e")
    places = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (-places + (int(exponent) if exponent else 0))


def _check(actual, printed_rows):
    """``actual`` equals the printed table entry by entry, each to half its last printed digit."""
    rows = [r.split() for r in printed_rows] if isinstance(printed_rows[0], str) else printed_rows
    expected = np.array([[float(v) for v in row] for row in rows])
    tol = np.array([[_decimals(v) for v in row] for row in rows])
    actual = np.asarray(actual, dtype=float).reshape(expected.shape)
    err = np.abs(actual - expected)
    assert np.all(err <= tol * (1 + 1e-9)), f"largest miss {np.max(err - tol):.3g}:\n{actual}\n{expected}"


@pytest.fixture(scope="module")
def p560():
    r = symkin.load("puma560")
    f = {k: r.numeric(k) for k in ("fk", "M", "C", "g", "tau", "qdd")}
    f["J0"] = r.numeric("jacobian")
    f["Je"] = r.numeric("jacobian", frame="body")
    f["robot"] = r
    return f


def test_the_parameters_are_the_toolbox_model(p560):
    """Puma560.py / mdl_puma560.m, link by link: (a, d, alpha), m, r (COM in the link frame), I =
    [Lxx, Lyy, Lzz] about the COM (products zero); d1 = 0 here, as in the MATLAB model."""
    r = p560["robot"]
    toolbox = [
        ((0, 0, PI / 2), 0, [0, 0, 0], [0, 0.35, 0]),
        ((0.4318, 0, 0), 17.4, [-0.3638, 0.006, 0.2275], [0.13, 0.524, 0.539]),
        ((0.0203, 0.15005, -PI / 2), 4.8, [-0.0203, -0.0141, 0.070], [0.066, 0.086, 0.0125]),
        ((0, 0.4318, PI / 2), 0.82, [0, 0.019, 0], [1.8e-3, 1.3e-3, 1.8e-3]),
        ((0, 0, -PI / 2), 0.34, [0, 0, 0], [0.3e-3, 0.4e-3, 0.3e-3]),
        ((0, 0, 0), 0.09, [0, 0, 0.032], [0.15e-3, 0.15e-3, 0.04e-3]),
    ]
    values = r.parameter_values
    for j, ((a, d, alpha), m, com, inertia) in zip(r.joints, toolbox):
        t = {k: float(sp.sympify(v).subs(values)) for k, v in j.table.items()}
        assert (t["a"], t["d"], t["theta"]) == (a, d, 0) and t["alpha"] == pytest.approx(alpha, abs=1e-15)
        assert float(j.link.mass) == m
        assert [float(c) for c in j.link.com] == com
        assert np.array_equal(np.array(j.link.inertia, dtype=float), np.diag(inertia))


# --------------------------------------------------------------------------- kinematics

def test_fkine_kinematics_notebook(p560):
    # kinematics.ipynb: p560.fkine(p560.qn) (frame 0 on the pedestal: z + 0.67183)
    T = np.array(p560["fk"](QN))
    T[2, 3] += PEDESTAL
    _check(T, ["0 0 1 0.5963", "0 1 0 -0.15005", "-1 0 0 0.65748", "0 0 0 1"])


def test_fkine_icra2021(p560):
    T = np.array(p560["fk"]([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
    T[2, 3] += PEDESTAL
    _check(T, ["0.1217 -0.6067 -0.7856 0.2478",
               "0.8184 0.5092 -0.2665 -0.1259",
               "0.5617 -0.6105 0.5584 1.146",
               "0 0 0 1"])


def test_jacob0_and_jacobe_icra2021(p560):
    # The toolbox prints its round-off (1e-16, 1e-33) with 9 digits; an exact 0 and a round-off of
    # 1e-16 are the same number, so those entries are written 0 (see _check_with_roundoff).
    _check_with_roundoff(p560["J0"](QN), [
        [0.150050000, 0.0143542677, 0.319682976, 0, 0, 0],
        [0.596303149, 0, 0, 0, 0, 0],
        [0, 0.596303149, 0.290974440, 0, 0, 0],
        [0, 0, 0, 0.707106781, 0, 1.0],
        [0, -1.0, -1.0, 0, -1.0, 0],
        [1.0, 0, 0, -0.707106781, 0, 0]])
    _check_with_roundoff(p560["Je"](QN), [
        [0, -0.596303149, -0.290974440, 0, 0, 0],
        [0.596303149, 0, 0, 0, 0, 0],
        [0.150050000, 0.0143542677, 0.319682976, 0, 0, 0],
        [-1.0, 0, 0, 0.707106781, 0, 0],
        [0, -1.0, -1.0, 0, -1.0, 0],
        [0, 0, 0, 0.707106781, 0, 1.0]])
    _check_with_roundoff(p560["J0"](QR), [
        [0.15005, -0.8636, -0.4318, 0, 0, 0],
        [0.0203, 0, 0, 0, 0, 0],
        [0, 0.0203, 0.0203, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
        [0, -1.0, -1.0, 0, -1.0, 0],
        [1.0, 0, 0, 1.0, 0, 1.0]])


def _check_with_roundoff(actual, expected, rel=5e-9):
    """Entries the toolbox printed as round-off (here written 0: its 1e-15 .. 1e-33 relative to the
    largest entry) to 1e-14 of the largest entry; the others to half a unit of the 9th significant
    digit NumPy printed."""
    actual, expected = np.asarray(actual, dtype=float), np.array(expected, dtype=float)
    tol = np.where(expected == 0, 1e-14 * np.max(np.abs(expected)), rel * np.abs(expected))
    assert np.all(np.abs(actual - expected) <= tol), f"\n{actual}\n{expected}"


def test_manipulability_icra2021(p560):
    r = p560["robot"]
    J = np.array(p560["J0"](QN))
    assert r.evaluate("manipulability", QN) == pytest.approx(0.07861716534599998, rel=1e-13)
    assert math.sqrt(np.linalg.det(J[:3] @ J[:3].T)) == pytest.approx(0.11118146146764128, rel=1e-13)
    # Asada: min/max eigenvalue of the Cartesian inertia J^-T M J^-1
    Ji = np.linalg.inv(J)
    e = np.linalg.eigvalsh(Ji.T @ np.array(p560["M"](QN)) @ Ji)
    assert e.min() / e.max() == pytest.approx(0.0043746137281665, rel=1e-12)


# --------------------------------------------------------------------------- dynamics at qn

def test_inertia_coriolis_gravload_icra2021(p560):
    _check_with_roundoff(p560["M"](QN), [
        [3.65937541, -0.404361246, 0.100613648, -2.51695583e-03, 0, 0],
        [-0.404361246, 4.41374193, 0.350890665, 0, 2.35951307e-03, 0],
        [0.100613648, 0.350890665, 0.937841575, 0, 1.48016639e-03, 0],
        [-2.51695583e-03, 0, 0, 0.192531706, 0, 2.82842712e-05],
        [0, 2.35951307e-03, 1.48016639e-03, 0, 0.171348452, 0],
        [0, 0, 0, 2.82842712e-05, 0, 0.194104506]])
    _check_with_roundoff(p560["C"](QN, 0.1 * np.ones(6)), [
        [-2.66969622e-02, -1.29059829e-01, 1.69557253e-02, -3.34419803e-05, -2.78929620e-04, 6.00000000e-06],
        [6.27416462e-02, 3.85714300e-02, 7.71469941e-02, -1.55223544e-04, -1.24020873e-05, -5.85786438e-07],
        [-3.60731378e-02, -3.86676328e-02, -9.20686970e-05, -9.30443443e-05, -2.76206091e-04, -5.85786438e-07],
        [4.00101338e-05, 5.71808764e-05, -4.99832360e-06, 1.01080000e-05, 2.42501356e-05, -4.24264069e-06],
        [-1.75563492e-05, 9.62027261e-05, 1.84137394e-04, -2.42501356e-05, 0, -5.85786438e-07],
        [6.00000000e-06, 3.41421356e-06, 3.41421356e-06, 1.41421356e-06, 5.85786438e-07, 0]])
    g = [0, 31.6398804, 6.03513802, 0, 2.82528000e-02, 0]
    _check_with_roundoff(np.ravel(p560["g"](QN)), g, rel=5e-9)
    # rne(qn, 0, 0) is the gravity load: the printed -1.6e-15 of joint 1 is round-off
    _check_with_roundoff(np.ravel(p560["tau"](QN, np.zeros(6), np.zeros(6))), g, rel=5e-9)


def test_rne_test_dhrobot(p560):
    """tests/test_DHRobot.py::test_rne: rne with friction (every q̇ > 0), without gravity, with fext."""
    tau, g = p560["tau"], np.ravel(p560["g"](QN))
    z, o = np.zeros(6), np.ones(6)
    _check(np.ravel(tau(QN, z, o)), [["3.35311", "36.0025", "7.42596", "0.190043", "0.203441", "0.194133"]])
    _check(np.ravel(tau(QN, o, o)), [["32.4952", "60.867", "17.7436", "1.45452", "1.29911", "0.713781"]])
    _check(np.ravel(tau(QN, o, z)), [["29.1421", "56.5044", "16.3528", "1.26448", "1.12392", "0.519648"]])
    # gravity=[0, 0, 0]: the same without g(q)
    _check(np.ravel(tau(QN, o, o)) - g, [["32.4952", "29.2271", "11.7085", "1.45452", "1.27086", "0.713781"]])
    # fext = [1, 2, 3, 1, 2, 3], the end effector's wrench in its own frame: g + J_e^T fext
    wrench = np.array([1, 2, 3, 1, 2, 3])
    _check(g + np.array(p560["Je"](QN)).T @ wrench,
           [["0.642756", "29.0866", "4.70321", "2.82843", "-1.97175", "3"]])
    # the same through symkin's statics (tau = J^T F in the body frame)
    statics = p560["robot"].evaluate("statics", QN, wrench=wrench, frame="body")
    _check(g + np.ravel(statics), [["0.642756", "29.0866", "4.70321", "2.82843", "-1.97175", "3"]])


def _cartesian_inertia(p560, q):
    J = np.array(p560["J0"](q))
    return np.linalg.inv(J @ np.linalg.solve(np.array(p560["M"](q)), J.T))


def test_inertia_x_test_dhrobot(p560):
    _check(_cartesian_inertia(p560, QN), [
        "17.2954 -2.7542 -9.6233 -0.0000 0.2795 0.0000",
        "-2.7542 12.1909 1.2459 -0.3254 -0.0703 -0.9652",
        "-9.6233 1.2459 13.3348 -0.0000 0.2767 -0.0000",
        "-0.0000 -0.3254 -0.0000 0.1941 0.0000 0.1941",
        "0.2795 -0.0703 0.2767 0.0000 0.1713 0.0000",
        "0.0000 -0.9652 -0.0000 0.1941 0.0000 0.5791"])


# --------------------------------------------------------------------------- MATLAB unit tests

Q1 = np.array([0, PI / 4, -PI, 1, PI / 4, 0])
Q2 = np.array([0, PI / 2, -PI, 1, PI / 2, 0])


def test_gravload_inertia_serial_link_test(p560):
    _check(np.ravel(p560["g"](Q1)), ["-0.0000 31.6334 6.0286 -0.0119 0.0218 0"])
    _check(np.ravel(p560["g"](Q2)), ["0.0000 7.7198 8.7439 -0.0238 -0.0000 0"])
    _check(p560["M"](Q1), [
        "3.6591 -0.4042 0.1013 -0.0021 -0.0015 -0.0000",
        "-0.4042 4.4128 0.3504 -0.0008 0.0017 0.0000",
        "0.1013 0.3504 0.9377 -0.0008 0.0008 0.0000",
        "-0.0021 -0.0008 -0.0008 0.1925 0.0000 0.0000",
        "-0.0015 0.0017 0.0008 0.0000 0.1713 0.0000",
        "-0.0000 0.0000 0.0000 0.0000 0.0000 0.1941"])
    _check(p560["M"](Q2), [
        "2.6621 -0.6880 0.0035 -0.0007 -0.0010 0.0000",
        "-0.6880 4.4114 0.3487 -0.0010 0.0015 0.0000",
        "0.0035 0.3487 0.9359 -0.0010 0.0003 0.0000",
        "-0.0007 -0.0010 -0.0010 0.1926 0.0000 0.0000",
        "-0.0010 0.0015 0.0003 0.0000 0.1713 0.0000",
        "0.0000 0.0000 0.0000 0.0000 0.0000 0.1941"])
    _check(np.array(p560["M"](Q1)) @ (0.5 * np.ones(6)), ["1.6763 2.1799 0.6947 0.0944 0.0861 0.0971"])


def test_coriolis_cinertia_serial_link_test(p560):
    _check(p560["C"](Q1, 0.5 * np.ones(6)), [
        "-0.1336 -0.6458 0.0845 0.0005 -0.0008 0.0000",
        "0.3136 0.1922 0.3851 -0.0018 -0.0007 0.0000",
        "-0.1803 -0.1934 -0.0005 -0.0009 -0.0014 0.0000",
        "0.0007 0.0008 0.0003 0.0001 0.0003 -0.0000",
        "-0.0004 0.0005 0.0005 -0.0003 -0.0000 -0.0000",
        "0.0000 0.0000 0.0000 -0.0000 0.0000 0"])
    _check(p560["C"](Q2, 0.2 * np.ones(6)), [
        "-0.0715 -0.1242 -0.0534 0.0008 -0.0001 -0.0000",
        "0.0731 0.0765 0.1535 -0.0009 -0.0007 0.0000",
        "-0.0023 -0.0772 -0.0003 -0.0004 -0.0007 0.0000",
        "0.0004 0.0006 0.0003 0.0000 0.0002 -0.0000",
        "0.0002 0.0004 0.0004 -0.0002 0.0000 0.0000",
        "-0.0000 0.0000 0.0000 -0.0000 -0.0000 0"])
    _check(_cartesian_inertia(p560, Q1), [
        "18.0741 -2.2763 -8.8446 -0.0283 0.7541 -0.4015",
        "-2.2763 11.2461 1.7238 -0.0750 0.2214 -0.4733",
        "-8.8446 1.7238 14.1135 -0.0300 0.7525 -0.4032",
        "-0.0283 -0.0750 -0.0300 0.1377 -0.0171 0.0492",
        "0.7541 0.2214 0.7525 -0.0171 0.4612 -0.2461",
        "-0.4015 -0.4733 -0.4032 0.0492 -0.2461 0.3457"])


def test_rne_and_accel_with_friction_serial_link_test(p560):
    """rne2_test and accel_test: the torque includes the friction of q̇ = [0 1 0 0 2 0] (Coulomb only
    where q̇ ≠ 0), and accel integrates that torque back at another state, every q̇ = 0.5 > 0."""
    qz = np.array([0, 1, 0, 0, 2, 0])
    _check(np.ravel(p560["tau"](Q1, qz, qz)), ["-0.9748 59.1306 5.9889 -0.0108 1.8872 0.0001"])
    # accel_test: accel(q = qz, qd = 0.5, tau = rne(p560.qn, qz, qz)), the test's own (reused) names
    Q = np.ravel(p560["tau"](QN, qz, qz))
    _check(np.ravel(p560["qdd"](qz, 0.5 * np.ones(6), Q)), ["-9.3397 4.9666 1.6095 -5.4305 5.9885 -2.1228"])
    q3 = [np.ravel(p560["tau"](Q1, [0, 1, 0, 0, 2, 0], [0, 1, 0, 0, 2, 0])),
          np.ravel(p560["tau"](Q2, [0, 0.5, 0, 0, 1, 0], [0, 0.5, 0, 0, 1, 0]))]
    _check(np.ravel(p560["qdd"]([0, 1, 0, 0, 2, 0], 0.1 * np.ones(6), q3[0])),
           ["-8.2760 5.8119 3.1487 -4.6392 6.9558 -1.6774"])
    _check(np.ravel(p560["qdd"]([0, 0.5, 0, 0, 1, 0], 0.2 * np.ones(6), q3[1])),
           ["-8.3467 -4.8514 6.0575 -4.9232 3.1244 -1.7861"])
