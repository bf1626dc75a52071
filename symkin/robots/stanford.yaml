# The Stanford arm (RRP + spherical wrist), standard DH, as in Spong, Hutchinson &
# Vidyasagar, Robot Modeling and Control (Wiley 2006), Sec. 3.3, the Stanford manipulator
# example:
#   link  a_i  alpha_i  d_i   theta_i
#   1     0    -pi/2    0     q1
#   2     0    pi/2     d2    q2
#   3     0    0        q3    0        (prismatic boom)
#   4     0    -pi/2    0     q4
#   5     0    pi/2     0     q5
#   6     0    0        d6    q6
# Spong's table is symbolic; the values are d2 = 0.154 m, the shoulder offset in Corke's
# robotics-toolbox `Stanford.py` (after Paul, Robot Manipulators, MIT Press 1981, and Stanford
# AIM-177), and d6 = 0.263 m, the wrist-centre-to-flange distance commonly quoted after Paul
# 1981 (Corke's Python model leaves d6 = 0; this number is not checked against Paul here).
# Limits: Corke's `Stanford.py` (after Paul 1981): +-170 deg for joints 1, 2, 4, 6,
# +-90 deg for joint 5, and the boom travel q3 in [12, 50] inch = [0.3048, 1.27] m.
# Link masses: Paul 1981, Table 6.5, as transcribed in Corke's `Stanford.py`
# (9.29, 5.01, 4.25, 1.08, 0.63, 0.51 kg). The published COMs and inertias there mix units,
# so this model uses SIMPLE inertials instead (illustrative shapes chosen here): links 1, 2
# are solid spheres of radius 0.1 m and links 4, 5 of radius 0.05 m centred at their frame
# origins (on the joint axes; central inertia 2/5 m r^2), the boom (link 3) is a uniform thin
# rod of length Lb = 1.27 m (the full travel) along z3 ending at frame 3 (COM at -Lb/2,
# central inertia m3 Lb^2/12 about x3 and y3), and link 6 is a solid sphere of radius 0.04 m
# halfway along d6. Every link has a positive-definite inertia, so M(q) is invertible.
name: stanford
convention: dh
parameters:
  d2: 0.154
  d6: 0.263
  Lb: 1.27
  m1: 9.29
  m2: 5.01
  m3: 4.25
  m4: 1.08
  m5: 0.63
  m6: 0.51
joints:
  - name: q1
    type: revolute
    a: 0
    alpha: -pi/2
    d: 0
    theta: 0
    limits: [-170*pi/180, 170*pi/180]
    link: {mass: m1, com: [0, 0, 0], inertia: [2*m1*0.1**2/5, 2*m1*0.1**2/5, 2*m1*0.1**2/5, 0, 0, 0]}
  - name: q2
    type: revolute
    a: 0
    alpha: pi/2
    d: d2
    theta: 0
    limits: [-170*pi/180, 170*pi/180]
    link: {mass: m2, com: [0, 0, 0], inertia: [2*m2*0.1**2/5, 2*m2*0.1**2/5, 2*m2*0.1**2/5, 0, 0, 0]}
  - name: q3
    type: prismatic
    a: 0
    alpha: 0
    d: 0
    theta: 0
    limits: [12*0.0254, 50*0.0254]
    link: {mass: m3, com: [0, 0, -Lb/2], inertia: [m3*Lb**2/12, m3*Lb**2/12, 0, 0, 0, 0]}
  - name: q4
    type: revolute
    a: 0
    alpha: -pi/2
    d: 0
    theta: 0
    limits: [-170*pi/180, 170*pi/180]
    link: {mass: m4, com: [0, 0, 0], inertia: [2*m4*0.05**2/5, 2*m4*0.05**2/5, 2*m4*0.05**2/5, 0, 0, 0]}
  - name: q5
    type: revolute
    a: 0
    alpha: pi/2
    d: 0
    theta: 0
    limits: [-90*pi/180, 90*pi/180]
    link: {mass: m5, com: [0, 0, 0], inertia: [2*m5*0.05**2/5, 2*m5*0.05**2/5, 2*m5*0.05**2/5, 0, 0, 0]}
  - name: q6
    type: revolute
    a: 0
    alpha: 0
    d: d6
    theta: 0
    limits: [-170*pi/180, 170*pi/180]
    link: {mass: m6, com: [0, 0, -d6/2], inertia: [2*m6*0.04**2/5, 2*m6*0.04**2/5, 2*m6*0.04**2/5, 0, 0, 0]}
