<!--
  The Robotiq 2F-85 gripper of MuJoCo Menagerie (google-deepmind/mujoco_menagerie, robotiq_2f85/2f85.xml,
  commit 1afc8be64233dcfe943b2fe0c505ec1e87a0a13e), with its meshes stripped for symkin's tests.

  Changed from the original (everything else is as Menagerie has it):
  * the <asset> block (meshes, materials) and every <geom> removed, with the geom default classes
    "visual", "collision", "pad_box1", "pad_box2" and the mesh scale default: the bodies carry explicit
    <inertial> elements, so their mass properties are unchanged (the pad boxes had mass="0"), and with
    no geoms there are no contacts;
  * the two "silicone_pad" bodies removed (they held a visual mesh only, no inertial), and
    meshdir dropped from <compiler>.
  Kept: the joints and their classes (armature, damping, the spring link's stiffness), the fixed
  tendon "split" and its actuator, the two <connect> loops and the <joint> coupling with their solref
  and solimp.

  Menagerie's licence for the directory robotiq_2f85/ (BSD-2-Clause):

  Copyright (c) 2013, ROS-Industrial
  All rights reserved.

  Redistribution and use in source and binary forms, with or without modification,
  are permitted provided that the following conditions are met:

    Redistributions of source code must retain the above copyright notice, this
    list of conditions and the following disclaimer.

    Redistributions in binary form must reproduce the above copyright notice, this
    list of conditions and the following disclaimer in the documentation and/or
    other materials provided with the distribution.

  THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS" AND
  ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE IMPLIED
  WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE
  DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE FOR
  ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL DAMAGES
  (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR SERVICES;
  LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER CAUSED AND ON
  ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY, OR TORT
  (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS
  SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.
-->
<mujoco model="robotiq_2f85">
  <compiler angle="radian" autolimits="true"/>

  <option impratio="10"/>

  <default>
    <default class="2f85">
      <general biastype="affine"/>

      <joint axis="1 0 0"/>
      <default class="driver">
        <joint range="0 0.8" armature="0.005" damping="0.1" solimplimit="0.95 0.99 0.001"
            solreflimit="0.005 1"/>
      </default>
      <default class="follower">
        <joint range="-0.872664 0.872664" pos="0 -0.018 0.0065" solimplimit="0.95 0.99 0.001"
            solreflimit="0.005 1"/>
      </default>
      <default class="spring_link">
        <joint range="-0.29670597283 0.8" stiffness="0.05" springref="2.62" damping="0.00125"/>
      </default>
      <default class="coupler">
        <joint range="-1.57 0" solimplimit="0.95 0.99 0.001" solreflimit="0.005 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base_mount" pos="0 0 0.007" childclass="2f85">
      <body name="base" pos="0 0 0.0038" quat="1 0 0 -1">
        <inertial mass="0.777441" pos="0 -2.70394e-05 0.0354675" quat="1 -0.00152849 0 0"
            diaginertia="0.000260285 0.000225381 0.000152708"/>
        <site name="pinch" pos="0 0 0.145" type="sphere" group="5" rgba="0.9 0.9 0.9 1" size="0.005"/>
        <!-- Right-hand side 4-bar linkage -->
        <body name="right_driver" pos="0 0.0306011 0.054904">
          <inertial mass="0.00899563" pos="2.96931e-12 0.0177547 0.00107314"
              quat="0.681301 0.732003 0 0" diaginertia="1.72352e-06 1.60906e-06 3.22006e-07"/>
          <joint name="right_driver_joint" class="driver"/>
          <body name="right_coupler" pos="0 0.0315 -0.0041">
            <inertial mass="0.0140974" pos="0 0.00301209 0.0232175"
                quat="0.705636 -0.0455904 0.0455904 0.705636"
                diaginertia="4.16206e-06 3.52216e-06 8.88131e-07"/>
            <joint name="right_coupler_joint" class="coupler"/>
          </body>
        </body>
        <body name="right_spring_link" pos="0 0.0132 0.0609">
          <inertial mass="0.0221642" pos="-8.65005e-09 0.0181624 0.0212658"
              quat="0.663403 -0.244737 0.244737 0.663403"
              diaginertia="8.96853e-06 6.71733e-06 2.63931e-06"/>
          <joint name="right_spring_link_joint" class="spring_link"/>
          <body name="right_follower" pos="0 0.055 0.0375">
            <inertial mass="0.0125222" pos="0 -0.011046 0.0124786" quat="1 0.1664 0 0"
                diaginertia="2.67415e-06 2.4559e-06 6.02031e-07"/>
            <joint name="right_follower_joint" class="follower"/>
            <body name="right_pad" pos="0 -0.0189 0.01352">
              <inertial mass="0.0035" pos="0 -0.0025 0.0185" quat="0.707107 0 0 0.707107"
                  diaginertia="4.73958e-07 3.64583e-07 1.23958e-07"/>
            </body>
          </body>
        </body>
        <!-- Left-hand side 4-bar linkage -->
        <body name="left_driver" pos="0 -0.0306011 0.054904" quat="0 0 0 1">
          <inertial mass="0.00899563" pos="0 0.0177547 0.00107314" quat="0.681301 0.732003 0 0"
              diaginertia="1.72352e-06 1.60906e-06 3.22006e-07"/>
          <joint name="left_driver_joint" class="driver"/>
          <body name="left_coupler" pos="0 0.0315 -0.0041">
            <inertial mass="0.0140974" pos="0 0.00301209 0.0232175"
                quat="0.705636 -0.0455904 0.0455904 0.705636"
                diaginertia="4.16206e-06 3.52216e-06 8.88131e-07"/>
            <joint name="left_coupler_joint" class="coupler"/>
          </body>
        </body>
        <body name="left_spring_link" pos="0 -0.0132 0.0609" quat="0 0 0 1">
          <inertial mass="0.0221642" pos="-8.65005e-09 0.0181624 0.0212658"
              quat="0.663403 -0.244737 0.244737 0.663403"
              diaginertia="8.96853e-06 6.71733e-06 2.63931e-06"/>
          <joint name="left_spring_link_joint" class="spring_link"/>
          <body name="left_follower" pos="0 0.055 0.0375">
            <inertial mass="0.0125222" pos="0 -0.011046 0.0124786" quat="1 0.1664 0 0"
                diaginertia="2.67415e-06 2.4559e-06 6.02031e-07"/>
            <joint name="left_follower_joint" class="follower"/>
            <body name="left_pad" pos="0 -0.0189 0.01352">
              <inertial mass="0.0035" pos="0 -0.0025 0.0185" quat="1 0 0 1"
                  diaginertia="4.73958e-07 3.64583e-07 1.23958e-07"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base" body2="left_driver"/>
    <exclude body1="base" body2="right_driver"/>
    <exclude body1="base" body2="left_spring_link"/>
    <exclude body1="base" body2="right_spring_link"/>
    <exclude body1="right_coupler" body2="right_follower"/>
    <exclude body1="left_coupler" body2="left_follower"/>
  </contact>

  <!--
    This adds stability to the model by having a tendon that distributes the forces between both
    joints, such that the equality constraint doesn't have to do that much work in order to equalize
    both joints. Since both joints share the same sign, we split the force between both equally by
    setting coef=0.5
  -->
  <tendon>
    <fixed name="split">
      <joint joint="right_driver_joint" coef="0.5"/>
      <joint joint="left_driver_joint" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <connect anchor="0 0 0" body1="right_follower" body2="right_coupler" solimp="0.95 0.99 0.001"
        solref="0.005 1"/>
    <connect anchor="0 0 0" body1="left_follower" body2="left_coupler" solimp="0.95 0.99 0.001"
        solref="0.005 1"/>
    <joint joint1="right_driver_joint" joint2="left_driver_joint" polycoef="0 1 0 0 0"
        solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <!--
    The general actuator below is a customized position actuator (with some damping) where
    gainprm[0] != kp (see http://mujoco.org/book/modeling.html#position).
    The reason why gainprm[0] != kp is because the control input range has to be re-scaled to
    [0, 255]. The joint range is currently set at [0, 0.8], the control range is [0, 255] and
    kp = 100. Tau = Kp * scale * control_input - Kp * error, max(Kp * scale * control_input) = 0.8,
    hence scale = 0.8 * 100 / 255
  -->
  <actuator>
    <general class="2f85" name="fingers_actuator" tendon="split" forcerange="-5 5"
        ctrlrange="0 255" gainprm="0.3137255 0 0" biasprm="0 -100 -10"/>
  </actuator>
</mujoco>
