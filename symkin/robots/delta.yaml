# A Delta robot (Clavel's parallel robot), dimensions of the ABB FlexPicker IRB 360-1/1600 as tabulated by
# R. L. Williams II, "The Delta Parallel Robot: Kinematics Solutions" (Ohio University, 2016):
# base triangle side sB = 567 mm, platform triangle side sP = 76 mm, upper legs L = 524 mm,
# lower legs (parallelograms) l = 1244 mm. The shoulder axes sit at the midpoints of the base sides
# (radius sB / (2 sqrt 3)), the lower legs end at the midpoints of the platform sides (sP / (2 sqrt 3)).
# The masses are illustrative (Williams gives none).
#
# Model (docs/tutorials/delta.md): leg i (at 0, 120, 240 degrees about z) is an actuated shoulder theta_i
# and a universal joint (beta_i, gamma_i) at the elbow carrying the lower leg as one rod; the platform is
# carried by a passive Cartesian guide (x, y, z) that holds its orientation, as the parallelograms do;
# each lower leg's end is held on its platform point by a point constraint (3 x 3 rows, 12 joints, 3 DoF).
# Home (q = 0): the upper legs horizontal, the lower legs hanging straight down, the platform at the
# origin -- not an assembled pose: symkin.assemble closes the loops.
name: delta
convention: poe
parameters:
  sB: 0.567
  sP: 0.076
  L: 0.524
  l: 1.244
  m_arm: 0.5
  m_rod: 0.2
  m_p: 0.3
  I_p: 0.0005
gravity: [0, 0, -9.81]
home: {xyz: [0, 0, 0]}
joints:
  - name: theta1
    limits: [-pi/2, pi/2]
    type: revolute
    parent: base
    axis: [-(0), 1, 0]
    point: [sB/(2*sqrt(3))*(1), sB/(2*sqrt(3))*(0), 0]
    link: {mass: m_arm, com: [(sB/(2*sqrt(3)) + L/2)*(1), (sB/(2*sqrt(3)) + L/2)*(0), 0],
           inertia: [m_arm*L**2/12*(1 - (1)**2), m_arm*L**2/12*(1 - (0)**2), m_arm*L**2/12, -m_arm*L**2/12*(1)*(0), 0, 0]}
  - name: beta1
    limits: [-pi, pi]
    type: revolute
    axis: [-(0), 1, 0]
    point: [(sB/(2*sqrt(3)) + L)*(1), (sB/(2*sqrt(3)) + L)*(0), 0]
  - name: gamma1
    limits: [-pi, pi]
    type: revolute
    axis: [1, 0, 0]
    point: [(sB/(2*sqrt(3)) + L)*(1), (sB/(2*sqrt(3)) + L)*(0), 0]
    link: {mass: m_rod, com: [(sB/(2*sqrt(3)) + L)*(1), (sB/(2*sqrt(3)) + L)*(0), -l/2], inertia: [m_rod*l**2/12, m_rod*l**2/12, 0, 0, 0, 0]}
  - name: theta2
    limits: [-pi/2, pi/2]
    type: revolute
    parent: base
    axis: [-(sqrt(3)/2), -1/2, 0]
    point: [sB/(2*sqrt(3))*(-1/2), sB/(2*sqrt(3))*(sqrt(3)/2), 0]
    link: {mass: m_arm, com: [(sB/(2*sqrt(3)) + L/2)*(-1/2), (sB/(2*sqrt(3)) + L/2)*(sqrt(3)/2), 0],
           inertia: [m_arm*L**2/12*(1 - (-1/2)**2), m_arm*L**2/12*(1 - (sqrt(3)/2)**2), m_arm*L**2/12, -m_arm*L**2/12*(-1/2)*(sqrt(3)/2), 0, 0]}
  - name: beta2
    limits: [-pi, pi]
    type: revolute
    axis: [-(sqrt(3)/2), -1/2, 0]
    point: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(sqrt(3)/2), 0]
  - name: gamma2
    limits: [-pi, pi]
    type: revolute
    axis: [-1/2, sqrt(3)/2, 0]
    point: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(sqrt(3)/2), 0]
    link: {mass: m_rod, com: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(sqrt(3)/2), -l/2], inertia: [m_rod*l**2/12, m_rod*l**2/12, 0, 0, 0, 0]}
  - name: theta3
    limits: [-pi/2, pi/2]
    type: revolute
    parent: base
    axis: [-(-sqrt(3)/2), -1/2, 0]
    point: [sB/(2*sqrt(3))*(-1/2), sB/(2*sqrt(3))*(-sqrt(3)/2), 0]
    link: {mass: m_arm, com: [(sB/(2*sqrt(3)) + L/2)*(-1/2), (sB/(2*sqrt(3)) + L/2)*(-sqrt(3)/2), 0],
           inertia: [m_arm*L**2/12*(1 - (-1/2)**2), m_arm*L**2/12*(1 - (-sqrt(3)/2)**2), m_arm*L**2/12, -m_arm*L**2/12*(-1/2)*(-sqrt(3)/2), 0, 0]}
  - name: beta3
    limits: [-pi, pi]
    type: revolute
    axis: [-(-sqrt(3)/2), -1/2, 0]
    point: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(-sqrt(3)/2), 0]
  - name: gamma3
    limits: [-pi, pi]
    type: revolute
    axis: [-1/2, -sqrt(3)/2, 0]
    point: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(-sqrt(3)/2), 0]
    link: {mass: m_rod, com: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(-sqrt(3)/2), -l/2], inertia: [m_rod*l**2/12, m_rod*l**2/12, 0, 0, 0, 0]}
  - name: x
    limits: [-1, 1]
    type: prismatic
    parent: base
    axis: [1, 0, 0]
  - name: y
    limits: [-1, 1]
    type: prismatic
    axis: [0, 1, 0]
  - name: z
    limits: [-2, 0]
    type: prismatic
    axis: [0, 0, 1]
    link: {mass: m_p, com: [0, 0, 0], inertia: [I_p, I_p, 2*I_p, 0, 0, 0]}
constraints:
  - {name: leg1, type: point, a: link3, a_offset: {xyz: [(sB/(2*sqrt(3)) + L)*(1), (sB/(2*sqrt(3)) + L)*(0), -l]},
     b: tool, b_offset: {xyz: [sP/(2*sqrt(3))*(1), sP/(2*sqrt(3))*(0), 0]}}
  - {name: leg2, type: point, a: link6, a_offset: {xyz: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(sqrt(3)/2), -l]},
     b: tool, b_offset: {xyz: [sP/(2*sqrt(3))*(-1/2), sP/(2*sqrt(3))*(sqrt(3)/2), 0]}}
  - {name: leg3, type: point, a: link9, a_offset: {xyz: [(sB/(2*sqrt(3)) + L)*(-1/2), (sB/(2*sqrt(3)) + L)*(-sqrt(3)/2), -l]},
     b: tool, b_offset: {xyz: [sP/(2*sqrt(3))*(-1/2), sP/(2*sqrt(3))*(-sqrt(3)/2), 0]}}
actuated: [theta1, theta2, theta3]
