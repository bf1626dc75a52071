"""How the built-in robots relate to the well-known models of the same arms (``symkin robots --details``).

Each note was checked numerically (tests/test_robot_notes.py, against the Robotics Toolbox for
Python 1.5 and example-robot-data 6 where installed): the relation holds at random joint values.
"""
from __future__ import annotations

SOURCES = {
    "planar2r": "textbook planar 2R arm (Spong, Hutchinson & Vidyasagar, Examples 3.1 and 7.3)",
    "planar3r": "textbook planar 3R arm (Spong, Hutchinson & Vidyasagar, Sec. 3.3; Craig, Example 3.3)",
    "puma560": "Unimation Puma 560, standard DH with Corke and Armstrong's dynamics (Robotics Toolbox)",
    "scara": "textbook SCARA, RRPR (Spong, Hutchinson & Vidyasagar, Sec. 3.3)",
    "stanford": "Stanford arm, RRP with a spherical wrist (Spong, Hutchinson & Vidyasagar, Sec. 3.3)",
    "ur5": "Universal Robots UR5, UR's published standard DH parameters",
    "panda": "Franka Emika Panda, Franka's modified DH parameters",
    "fourbar": "planar four-bar linkage, a Grashof crank-rocker closed by a point constraint (Freudenstein's equation)",
    "fivebar": "planar five-bar parallel robot (RR-RRR), two actuated cranks",
    "delta": "Delta robot with the ABB IRB 360-1/1600 dimensions of Williams, 'The Delta Parallel Robot: Kinematics Solutions'",
}

DIFFERENCES = {
    "puma560": [
        "frame 0 is at the shoulder (d1 = 0, as Corke's MATLAB mdl_puma560); the Robotics Toolbox for "
        "Python's Puma560 has d1 = 0.67183 m (frame 0 on the mounting surface, the 0.672 m pedestal): "
        "its T(q) = Tz(0.67183) * symkin's T(q)",
    ],
    "panda": [
        "the tool frame is the flange (the URDF's panda_link8), without the hand; the Robotics Toolbox's "
        "Panda ends at the hand: its T(q) = symkin's T(q) * Tz(0.103) * Rz(-pi/4)",
    ],
    "ur5": [
        "frame 0 is UR's DH base frame, the URDF's base_link rotated by pi about z: "
        "T_base_link_tool0(q) = Rz(pi) * symkin's T(q); the tool frame is the URDF's tool0 (the flange)",
    ],
}
