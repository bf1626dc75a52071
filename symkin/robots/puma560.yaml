# Unimation Puma 560, standard DH (Spong convention), with the widely used dynamic model.
#
# Source of every number: P. Corke, Robotics Toolbox for MATLAB `mdl_puma560` and
# robotics-toolbox-python `roboticstoolbox/models/DH/Puma560.py`, which take the kinematic
# and dynamic parameters from P. Corke and B. Armstrong-Helouvry, "A search for consensus
# among model parameters reported for the PUMA 560 robot", Proc. IEEE ICRA 1994,
# pp. 1608-1613 (after Armstrong, Khatib & Burdick 1986), and the joint limits from Wang &
# Chen, IEEE Trans. RA 7(4), 1991.
#   kinematics: a2 = 0.4318, a3 = 0.0203, d3 = 0.15005, d4 = 0.4318,
#               alpha = pi/2, 0, -pi/2, pi/2, -pi/2, 0 (Paul's signs). Frame 0 is at the
#               shoulder (d1 = 0, as in mdl_puma560; the Python model adds 0.672 m from the
#               mounting surface), so the tool frame 6 at q = 0 is at [0.4521, -0.15005, 0.4318].
#   links: masses 0, 17.4, 4.8, 0.82, 0.34, 0.09 kg; COMs r (link frame, m); inertias about
#          the COM [Lxx, Lyy, Lzz] (kg m^2, products zero). Link 1 has no measured mass
#          (Armstrong); its 0.35 kg m^2 about the shoulder axis (y1) is kept as given.
#   motors: Jm (motor-side rotor inertia, kg m^2) and gear ratio G; the model adds the
#          reflected inertia G^2 Jm on the diagonal of M.
#   friction: Corke gives the viscous B and Coulomb Tc = [Tc+, Tc-] at the MOTOR. symkin's
#          friction is per joint, tau_f = viscous*qd + (positive if qd > 0, -negative if qd < 0),
#          so they are moved to the joint side: viscous = G^2 B, coulomb = [|G| |Tc-|, |G| Tc+]
#          (the asymmetry of Tc kept, as the Robotics Toolbox's friction(): it returns -tau_f).
#          The expressions below keep Corke's numbers visible.
#   limits: Corke's qlim (degrees).
# With these numbers symkin reproduces Corke's published M, C, g and forward dynamics at
# qn = [0, pi/4, pi, 0, pi/4, 0] to his 4 printed decimals (tests/test_builtin_robots.py), and the
# toolbox's other published values (tests/test_puma560_published.py, docs/coming_from_rtb.md).
name: puma560
convention: dh
parameters:
  a2: 0.4318
  a3: 0.0203
  d3: 0.15005
  d4: 0.4318
joints:
  - name: q1
    type: revolute
    a: 0
    alpha: pi/2
    d: 0
    theta: 0
    limits: [-160*pi/180, 160*pi/180]
    link: {mass: 0, com: [0, 0, 0], inertia: [0, 0.35, 0, 0, 0, 0]}
    motor: {inertia: 200e-6, gear_ratio: -62.6111}
    friction: {viscous: 62.6111**2 * 1.48e-3, coulomb: [62.6111 * 0.435, 62.6111 * 0.395]}
  - name: q2
    type: revolute
    a: a2
    alpha: 0
    d: 0
    theta: 0
    limits: [-45*pi/180, 225*pi/180]
    link: {mass: 17.4, com: [-0.3638, 0.006, 0.2275], inertia: [0.13, 0.524, 0.539, 0, 0, 0]}
    motor: {inertia: 200e-6, gear_ratio: 107.815}
    friction: {viscous: 107.815**2 * 0.817e-3, coulomb: [107.815 * 0.071, 107.815 * 0.126]}
  - name: q3
    type: revolute
    a: a3
    alpha: -pi/2
    d: d3
    theta: 0
    limits: [-225*pi/180, 45*pi/180]
    link: {mass: 4.8, com: [-0.0203, -0.0141, 0.070], inertia: [0.066, 0.086, 0.0125, 0, 0, 0]}
    motor: {inertia: 200e-6, gear_ratio: -53.7063}
    friction: {viscous: 53.7063**2 * 1.38e-3, coulomb: [53.7063 * 0.105, 53.7063 * 0.132]}
  - name: q4
    type: revolute
    a: 0
    alpha: pi/2
    d: d4
    theta: 0
    limits: [-110*pi/180, 170*pi/180]
    link: {mass: 0.82, com: [0, 0.019, 0], inertia: [1.8e-3, 1.3e-3, 1.8e-3, 0, 0, 0]}
    motor: {inertia: 33e-6, gear_ratio: 76.0364}
    friction: {viscous: 76.0364**2 * 71.2e-6, coulomb: [76.0364 * 16.9e-3, 76.0364 * 11.2e-3]}
  - name: q5
    type: revolute
    a: 0
    alpha: -pi/2
    d: 0
    theta: 0
    limits: [-100*pi/180, 100*pi/180]
    link: {mass: 0.34, com: [0, 0, 0], inertia: [0.3e-3, 0.4e-3, 0.3e-3, 0, 0, 0]}
    motor: {inertia: 33e-6, gear_ratio: 71.923}
    friction: {viscous: 71.923**2 * 82.6e-6, coulomb: [71.923 * 14.5e-3, 71.923 * 9.26e-3]}
  - name: q6
    type: revolute
    a: 0
    alpha: 0
    d: 0
    theta: 0
    limits: [-266*pi/180, 266*pi/180]
    link: {mass: 0.09, com: [0, 0, 0.032], inertia: [0.15e-3, 0.15e-3, 0.04e-3, 0, 0, 0]}
    motor: {inertia: 33e-6, gear_ratio: 76.686}
    friction: {viscous: 76.686**2 * 36.7e-6, coulomb: [76.686 * 10.5e-3, 76.686 * 3.96e-3]}
