# A planar four-bar linkage (a Grashof crank-rocker), the loop cut at the rocker's ground pivot:
# a serial chain crank (q1) - coupler (q2) - rocker (q3) from the ground pivot O2 at the origin, whose
# tool (the rocker's free end) is held on the ground pivot O4 = (d, 0, 0) by a point constraint in the
# plane (rows x, y). Link lengths a (crank), b (coupler), c (rocker), d (ground): s + l = a + c <= b + d,
# so the crank turns fully (Grashof's condition). Uniform bars of mass m_i, centre at mid-length.
# Closure equation: Freudenstein (1955), K1 cos(theta4) - K2 cos(theta2) + K3 = cos(theta2 - theta4),
# K1 = d/a, K2 = d/c, K3 = (a^2 - b^2 + c^2 + d^2)/(2 a c); see docs/tutorials/fourbar.md.
name: fourbar
convention: dh
parameters:
  a: 0.1
  b: 0.35
  c: 0.3
  d: 0.4
  m1: 0.5
  m2: 1.2
  m3: 1.0
gravity: [0, -9.81, 0]
joints:
  - name: q1
    limits: [-pi, pi]
    a: a
    alpha: 0
    d: 0
    theta: 0
    link: {mass: m1, com: [-a/2, 0, 0], inertia: [0, m1*a**2/12, m1*a**2/12, 0, 0, 0]}
  - name: q2
    limits: [-pi, pi]
    a: b
    alpha: 0
    d: 0
    theta: 0
    link: {mass: m2, com: [-b/2, 0, 0], inertia: [0, m2*b**2/12, m2*b**2/12, 0, 0, 0]}
  - name: q3
    limits: [-pi, pi]
    a: c
    alpha: 0
    d: 0
    theta: 0
    link: {mass: m3, com: [-c/2, 0, 0], inertia: [0, m3*c**2/12, m3*c**2/12, 0, 0, 0]}
constraints:
  - {name: loop, type: point, a: tool, b: world, b_offset: {xyz: [d, 0, 0]}, axes: [x, y]}
actuated: [q1]
