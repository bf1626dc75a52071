<!-- A triple pendulum written for symkin's tests: angles in radians, the inertia of every body from
     its geoms (capsules, a box, a sphere; MuJoCo's compiler computes it), joints in the default
     class, a cart on a slide joint, and a welded body (no joint) carrying extra mass. -->
<mujoco model="geoms_pendulum">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option gravity="0 -1.5 -9.7"/>
  <default>
    <joint type="hinge" axis="0 1 0" damping="0.05"/>
    <geom density="800"/>
  </default>
  <worldbody>
    <body name="cart" pos="0 0 1">
      <joint name="slide" type="slide" axis="1 0 0" limited="true" range="-1 1"/>
      <geom type="box" size="0.2 0.1 0.05"/>
      <body name="p1" pos="0 0.12 0" euler="0 0.3 0">
        <joint name="h1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.03"/>
        <body name="p2" pos="0 0 -0.5" quat="0.98 0 0.199 0">
          <joint name="h2" axis="0 1 0.2"/>
          <geom type="capsule" fromto="0 0 0 0.1 0 -0.4" size="0.025"/>
          <body name="weight" pos="0.1 0 -0.4">
            <geom type="sphere" size="0.06" density="2500"/>
          </body>
          <body name="p3" pos="0.1 0 -0.4">
            <joint name="h3" axis="1 0 0" pos="0 0 0.01"/>
            <geom type="cylinder" fromto="0 0 0 0 0.05 -0.3" size="0.02"/>
            <body name="end" pos="0 0.05 -0.3"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
