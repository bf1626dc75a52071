# The two-link planar arm (Spong, Hutchinson & Vidyasagar, Example 3.1 and 7.3):
# links of length a1, a2 with their centres of mass at lc1, lc2 along the links,
# masses m1, m2 and central moments of inertia I1, I2 about the z axis.
name: planar2r
convention: dh
parameters:
  a1: 1.0
  a2: 0.8
  lc1: 0.5
  lc2: 0.4
  m1: 1.0
  m2: 0.8
  I1: 0.0833
  I2: 0.0427
gravity: [0, -9.81, 0]
joints:
  - name: q1
    type: revolute
    a: a1
    alpha: 0
    d: 0
    theta: 0
    limits: [-pi, pi]
    link: {mass: m1, com: [lc1 - a1, 0, 0], inertia: [0, 0, I1, 0, 0, 0]}
  - name: q2
    type: revolute
    a: a2
    alpha: 0
    d: 0
    theta: 0
    limits: [-pi, pi]
    link: {mass: m2, com: [lc2 - a2, 0, 0], inertia: [0, 0, I2, 0, 0, 0]}
