# SCARA arm (RRPR), standard DH, as in Spong, Hutchinson & Vidyasagar, Robot Modeling and
# Control (Wiley 2006), Sec. 3.3, the SCARA manipulator example:
#   link  a_i  alpha_i  d_i   theta_i
#   1     a1   0        0     q1
#   2     a2   pi       0     q2
#   3     0    0        q3    0        (prismatic, moving down along z2)
#   4     0    0        d4    q4
# Lengths, limits and masses are illustrative (chosen here, of the size of a small
# industrial SCARA such as the Adept One: 0.425 m + 0.375 m reach), not a datasheet.
# Simple inertials: links 1 and 2 are uniform thin rods along x_i (COM at -a_i/2 from
# frame i, central inertia m a^2/12 about y_i and z_i); the quill (link 3) is a point mass
# at frame 3; the tool (link 4) is a disc of mass m4 and radius 0.03 m about z4
# (I4 = m4 r^2/2) centred on frame 4.
name: scara
convention: dh
parameters:
  a1: 0.425
  a2: 0.375
  d4: 0.1
  m1: 2.0
  m2: 1.5
  m3: 0.5
  m4: 0.2
  I4: 0.2 * 0.03**2 / 2
joints:
  - name: q1
    type: revolute
    a: a1
    alpha: 0
    d: 0
    theta: 0
    limits: [-5*pi/6, 5*pi/6]
    link: {mass: m1, com: [-a1/2, 0, 0], inertia: [0, m1*a1**2/12, m1*a1**2/12, 0, 0, 0]}
  - name: q2
    type: revolute
    a: a2
    alpha: pi
    d: 0
    theta: 0
    limits: [-5*pi/6, 5*pi/6]
    link: {mass: m2, com: [-a2/2, 0, 0], inertia: [0, m2*a2**2/12, m2*a2**2/12, 0, 0, 0]}
  - name: q3
    type: prismatic
    a: 0
    alpha: 0
    d: 0
    theta: 0
    limits: [0, 0.2]
    link: {mass: m3, com: [0, 0, 0], inertia: [0, 0, 0, 0, 0, 0]}
  - name: q4
    type: revolute
    a: 0
    alpha: 0
    d: d4
    theta: 0
    limits: [-2*pi, 2*pi]
    link: {mass: m4, com: [0, 0, 0], inertia: [I4/2, I4/2, I4, 0, 0, 0]}
