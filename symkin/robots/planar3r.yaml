# The three-link planar arm (Spong, Hutchinson & Vidyasagar, Robot Modeling and Control,
# Sec. 3.3, the planar elbow arm with a third link; Craig, Introduction to
# Robotics, Example 3.3): all joint axes parallel (z), links of length a1, a2, a3 in the
# x-y plane, arm in a vertical plane with gravity along -y (as planar2r).
# Links are uniform thin rods along x_i: centre of mass at the middle (lc_i = a_i/2, so the
# COM is at lc_i - a_i from frame i, which sits at the tip of link i), and central inertia
# I_i = m_i a_i^2 / 12 about y_i and z_i (zero about the rod axis x_i).
# Values are illustrative: a = 1, 0.8, 0.5 m and rods of 1 kg/m (m_i = a_i kg).
name: planar3r
convention: dh
parameters:
  a1: 1.0
  a2: 0.8
  a3: 0.5
  lc1: 0.5
  lc2: 0.4
  lc3: 0.25
  m1: 1.0
  m2: 0.8
  m3: 0.5
  I1: 1.0 * 1.0**2 / 12
  I2: 0.8 * 0.8**2 / 12
  I3: 0.5 * 0.5**2 / 12
gravity: [0, -9.81, 0]
joints:
  - name: q1
    type: revolute
    a: a1
    alpha: 0
    d: 0
    theta: 0
    limits: [-pi, pi]
    link: {mass: m1, com: [lc1 - a1, 0, 0], inertia: [0, I1, I1, 0, 0, 0]}
  - name: q2
    type: revolute
    a: a2
    alpha: 0
    d: 0
    theta: 0
    limits: [-pi, pi]
    link: {mass: m2, com: [lc2 - a2, 0, 0], inertia: [0, I2, I2, 0, 0, 0]}
  - name: q3
    type: revolute
    a: a3
    alpha: 0
    d: 0
    theta: 0
    limits: [-pi, pi]
    link: {mass: m3, com: [lc3 - a3, 0, 0], inertia: [0, I3, I3, 0, 0, 0]}
