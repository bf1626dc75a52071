<!-- A 5-joint arm written for symkin's tests: <default> classes (nested, childclass), every frame
     form (quat, euler with eulerseq, axisangle, xyaxes, zaxis), angles in degrees, joint anchors
     away from the body origin, ref, armature, damping, frictionloss, a slide joint, two joints in
     one body, a second branch (a tree), explicit <inertial> (fullinertia and diaginertia + quat),
     and a site as the tool frame. -->
<mujoco model="classes_arm">
  <compiler angle="degree" eulerseq="zyx"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.4" armature="0.02"/>
    <default class="big">
      <joint armature="0.1" damping="1.5" frictionloss="0.3" range="-170 170" limited="true"/>
      <default class="wrist">
        <joint armature="0.01" damping="0.05" frictionloss="0.02" range="-120 120"/>
      </default>
    </default>
    <default class="linear">
      <joint type="slide" axis="0 0 1" damping="8" range="-0.1 0.25" limited="true"/>
    </default>
  </default>
  <worldbody>
    <body name="pedestal" pos="0.1 -0.05 0.2" quat="0.9238795325 0 0 0.3826834324">
      <inertial pos="0 0 0.05" mass="4" diaginertia="0.05 0.05 0.02"/>
      <body name="link1" pos="0 0 0.15" childclass="big">
        <joint name="j1" axis="0 0 1" pos="0.01 0 0"/>
        <inertial pos="0.02 0.01 0.1" quat="0.8 0.2 0.4 0.4" mass="2.2" diaginertia="0.031 0.027 0.012"/>
        <body name="link2" pos="0 0.05 0.2" euler="90 0 30">
          <joint name="j2" axis="0 1 0" ref="15"/>
          <inertial pos="0.15 0 0.01" mass="1.7" fullinertia="0.004 0.02 0.019 0.0004 -0.0003 0.0002"/>
          <body name="link3" pos="0.3 0 0" axisangle="1 1 0 40">
            <joint name="j3" axis="0 0.6 0.8" pos="0 0 -0.02" class="wrist"/>
            <joint name="j3b" axis="1 0 0" class="wrist"/>
            <inertial pos="0.1 0.005 0" mass="0.9" diaginertia="0.002 0.006 0.0055"/>
            <body name="slider" pos="0.2 0 0" xyaxes="0 1 0 -1 0 0">
              <joint name="d4" class="linear"/>
              <inertial pos="0 0 0.04" quat="0.5 0.5 -0.5 0.5" mass="0.4" diaginertia="0.0004 0.0003 0.0002"/>
              <site name="tool" pos="0 0 0.12" zaxis="0.2 0 1"/>
            </body>
          </body>
        </body>
        <body name="side" pos="0 -0.08 0.1" zaxis="0 -1 1">
          <joint name="s1" axis="1 0 0" range="-45 45" ref="-10"/>
          <inertial pos="0 0 0.07" mass="0.6" diaginertia="0.001 0.0012 0.0005"/>
          <body name="side_tip" pos="0 0 0.14"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
