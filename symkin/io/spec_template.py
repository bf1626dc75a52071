"""The commented starting spec ``symkin init SPEC.yaml`` writes: a three-joint arm (a vertical base
joint, a shoulder and an elbow) in standard DH, every field a newcomer needs, each explained.

It loads as written (``symkin check my_arm.yaml`` passes); edit the numbers into your own arm's.
"""
from __future__ import annotations

from ..names import sanitize_robot_name

TEMPLATE = """\
# {name}: a robot spec for symkin (the format: docs/spec.md in symkin's documentation).
# Written by `symkin init`. Replace the numbers with your arm's, then try:
#   symkin check {file}            # the model's identities at random states
#   symkin derive {file} --fk      # the forward kinematics, textbook style
#   symkin eval {file} fk --q 0,0.5,-0.5
# Units: metres, radians, kilograms, seconds (SI throughout).
name: {name}
# dh: standard (distal) Denavit-Hartenberg, T_i = Rz(theta) Tz(d) Tx(a) Rx(alpha);
# mdh: modified (Craig); poe: product of exponentials (axis and point per joint, plus home).
convention: dh
# Named constants: every field below may use them in expressions (a2/2, pi/2, ...). A name
# given no value here stays symbolic in `symkin derive`.
parameters:
  d1: 0.30      # height of the shoulder above the base
  a2: 0.40      # upper arm length
  a3: 0.35      # forearm length
  m2: 2.0       # upper arm mass
  m3: 1.5       # forearm mass
# Gravity in the base frame (default [0, 0, -9.81]: z up).
gravity: [0, 0, -9.81]
joints:
  - name: q1            # the joint variable's name (theta for a revolute joint, d for a prismatic one)
    type: revolute      # revolute | prismatic | fixed
    a: 0                # DH link length
    alpha: pi/2         # DH link twist
    d: d1               # DH offset along z
    theta: 0            # DH angle offset (added to q1)
    limits: [-pi, pi]   # position limits (rad; m for prismatic)
    velocity_limit: 2.0 # rad/s (optional)
    effort_limit: 50    # N m (optional)
    # the link this joint moves: mass (kg), centre of mass (m) and inertia about the centre of mass
    # [ixx, iyy, izz, ixy, ixz, iyz] (kg m^2), both in this joint's link frame
    link: {{mass: 3.0, com: [0, -0.05, 0], inertia: [0.02, 0.02, 0.015, 0, 0, 0]}}
    # friction torque = viscous * qd + coulomb * sign(qd)
    friction: {{viscous: 0.1, coulomb: 0.05}}
  - name: q2
    type: revolute
    a: a2
    alpha: 0
    d: 0
    theta: 0
    limits: [-pi/2, pi/2]
    link: {{mass: m2, com: [-a2/2, 0, 0], inertia: [0.001, m2*a2**2/12, m2*a2**2/12, 0, 0, 0]}}
    friction: {{viscous: 0.1, coulomb: 0.05}}
  - name: q3
    type: revolute
    a: a3
    alpha: 0
    d: 0
    theta: 0
    limits: [-2.5, 2.5]
    link: {{mass: m3, com: [-a3/2, 0, 0], inertia: [0.001, m3*a3**2/12, m3*a3**2/12, 0, 0, 0]}}
    friction: {{viscous: 0.1, coulomb: 0.05}}
"""


def template(path: str) -> str:
    """The template's text for ``path`` (its robot named after the file: ``my_arm.yaml`` -> ``my_arm``)."""
    import os
    stem = os.path.basename(str(path))
    for suffix in (".yaml", ".yml"):
        if stem.lower().endswith(suffix):
            stem = stem[: -len(suffix)]
    return TEMPLATE.format(name=sanitize_robot_name(stem, "my_arm"), file=os.path.basename(str(path)))
