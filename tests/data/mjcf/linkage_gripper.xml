<!-- A two-finger linkage gripper written for symkin's tests, with the closed linkage of the Robotiq 2F-85
     (MuJoCo Menagerie's robotiq_2f85 closes it the same way): on each side a driver and a spring link
     hinged on the base, a follower hinged at the driver's end, the spring link's tip held on the follower
     by a <connect> equality (a planar four-bar), and the two drivers coupled by a <joint> equality.
     The loops are closed at the reference configuration (MuJoCo computes the second anchor there).
     Contacts are off (the fingers' geoms would touch). 6 hinges, 2 x 3 + 1 constraint rows, 1 DoF. -->
<mujoco model="linkage_gripper">
  <compiler angle="radian"/>
  <option timestep="0.001">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <inertial pos="0 0 0" mass="0.3" diaginertia="1e-4 1e-4 1e-4"/>
      <body name="right_driver" pos="0.02 0 0">
        <joint name="right_driver_joint" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.025" mass="0.02" diaginertia="5e-6 5e-6 1e-6"/>
        <body name="right_follower" pos="0 0 0.05">
          <joint name="right_follower_joint" type="hinge" axis="0 1 0"/>
          <inertial pos="0.004 0 0.012" mass="0.015" diaginertia="2e-6 2e-6 1e-6"/>
        </body>
      </body>
      <body name="right_spring" pos="0.035 0 0.01">
        <joint name="right_spring_joint" type="hinge" axis="0 1 0"/>
        <inertial pos="-0.0025 0 0.03" mass="0.01" diaginertia="3e-6 3e-6 5e-7"/>
      </body>
      <body name="left_driver" pos="-0.02 0 0">
        <joint name="left_driver_joint" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0.025" mass="0.02" diaginertia="5e-6 5e-6 1e-6"/>
        <body name="left_follower" pos="0 0 0.05">
          <joint name="left_follower_joint" type="hinge" axis="0 -1 0"/>
          <inertial pos="-0.004 0 0.012" mass="0.015" diaginertia="2e-6 2e-6 1e-6"/>
        </body>
      </body>
      <body name="left_spring" pos="-0.035 0 0.01">
        <joint name="left_spring_joint" type="hinge" axis="0 -1 0"/>
        <inertial pos="0.0025 0 0.03" mass="0.01" diaginertia="3e-6 3e-6 5e-7"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="right_loop" body1="right_spring" body2="right_follower" anchor="-0.005 0 0.06"
             solref="0.002 1" solimp="0.9999 0.9999 0.001"/>
    <connect name="left_loop" body1="left_spring" body2="left_follower" anchor="0.005 0 0.06"
             solref="0.002 1" solimp="0.9999 0.9999 0.001"/>
    <joint name="mirror" joint1="left_driver_joint" joint2="right_driver_joint" polycoef="0 1 0 0 0"
           solref="0.002 1" solimp="0.9999 0.9999 0.001"/>
  </equality>
</mujoco>
