# A planar five-bar linkage (a 2-DoF parallel robot, the "RR-RRR" planar manipulator of the textbooks:
# e.g. Merlet, Parallel Robots, 2nd ed., Sec. 1.4): two actuated cranks t1, t2 on the ground at
# (0, 0) and (d, 0), two distal links meeting at the end effector P. The loop is cut at P: the left
# arm (t1, p1) and the right arm (t2, p2) are two branches from the base; the end of the left arm is held
# on the tool (the end of the right arm, P) by a point constraint in the plane (rows x, y).
# Home (q = 0): both arms straight up (not assembled). Dimensions illustrative; uniform bars.
name: fivebar
convention: poe
parameters:
  d: 0.15
  l1: 0.2
  l2: 0.3
  m1: 0.4
  m2: 0.3
gravity: [0, -9.81, 0]
home: {xyz: [d, l1 + l2, 0]}
joints:
  - name: t1
    limits: [-pi, pi]
    type: revolute
    axis: [0, 0, 1]
    point: [0, 0, 0]
    link: {mass: m1, com: [0, l1/2, 0], inertia: [m1*l1**2/12, 0, m1*l1**2/12, 0, 0, 0]}
  - name: p1
    limits: [-pi, pi]
    type: revolute
    axis: [0, 0, 1]
    point: [0, l1, 0]
    link: {mass: m2, com: [0, l1 + l2/2, 0], inertia: [m2*l2**2/12, 0, m2*l2**2/12, 0, 0, 0]}
  - name: t2
    limits: [-pi, pi]
    type: revolute
    parent: base
    axis: [0, 0, 1]
    point: [d, 0, 0]
    link: {mass: m1, com: [d, l1/2, 0], inertia: [m1*l1**2/12, 0, m1*l1**2/12, 0, 0, 0]}
  - name: p2
    limits: [-pi, pi]
    type: revolute
    axis: [0, 0, 1]
    point: [d, l1, 0]
    link: {mass: m2, com: [d, l1 + l2/2, 0], inertia: [m2*l2**2/12, 0, m2*l2**2/12, 0, 0, 0]}
constraints:
  - {name: P, type: point, a: link2, a_offset: {xyz: [0, l1 + l2, 0]}, b: tool, axes: [x, y]}
actuated: [t1, t2]
