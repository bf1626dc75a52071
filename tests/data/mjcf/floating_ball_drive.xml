<mujoco model="floating_ball_drive">
  <!-- floating_ball.xml with drives: the free joint's armature and damping, the ball joint's armature, damping and
       frictionloss, the hinges' armature and damping (tests/test_floating_mujoco.py) -->
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="torso" pos="0.1 -0.2 1.0" quat="0.9 0.1 0.3 -0.2">
      <joint name="root" type="free" armature="0.2" damping="0.7"/>
      <inertial pos="0.02 -0.01 0.05" mass="4.0" diaginertia="0.3 0.2 0.1"/>
      <body name="upper_arm" pos="0.1 0.25 0.3" euler="0.2 -0.1 0.4">
        <joint name="shoulder" type="ball" pos="0 0 0.02" armature="0.03" damping="0.5" frictionloss="0.1"/>
        <inertial pos="0 0.1 0.02" mass="1.2" fullinertia="0.02 0.01 0.015 0.001 -0.002 0.0005"/>
        <body name="forearm" pos="0 0.3 0">
          <joint name="elbow" type="hinge" axis="1 0 0.3" pos="0 0.01 0" armature="0.01" damping="0.2"/>
          <inertial pos="0.01 0.12 0" mass="0.8" diaginertia="0.01 0.004 0.009"/>
        </body>
      </body>
      <body name="thigh" pos="0 -0.1 -0.2">
        <joint name="hip" type="hinge" axis="0 1 0" armature="0.02" damping="0.3"/>
        <inertial pos="0 0 -0.15" mass="2.0" diaginertia="0.05 0.05 0.01"/>
      </body>
    </body>
  </worldbody>
</mujoco>
