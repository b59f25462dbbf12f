<!--
  Drawer: pull open the target drawer of a three-drawer cabinet (prismatic joints).
  World: x away from the operator, y left, z up. The cabinet is a mocap body (pose sampled per episode, part
  of the state); its local +x points out of the cabinet's front towards the operator, and each drawer slides
  along local +x, 0 (closed) to 0.30 m. Drawer fronts are at local x = 0, handles 6 cm in front of them.
  A visual marker (mocap body "target_marker") shows which drawer to open.
-->
<mujoco model="drawer">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal" iterations="10" ls_iterations="5"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0"/>
  </visual>
  <default>
    <geom contype="1" conaffinity="3" condim="3" friction="1 0.01 0.001" group="0"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="1"/></default>
    <default class="carcass"><geom type="box" rgba="0.55 0.45 0.33 1"/></default>
  </default>
  <worldbody>
    <light pos="0 0 2.5" dir="0 0 -1" directional="true" castshadow="false"/>
    <light pos="-1 0 2" dir="1 0 -1" castshadow="false" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.35 0.37 0.4 1" contype="0" conaffinity="0"/>
    <camera name="external" pos="-0.45 -0.6 1.25" xyaxes="0.8 -0.6 0 0.25 0.33 0.91" fovy="60"/>
    <body name="target_marker" mocap="true" pos="0.5 0.25 0.9">
      <geom class="visual" type="sphere" size="0.02" rgba="0.1 0.9 0.2 1"/>
    </body>
    <body name="cabinet" mocap="true" pos="0.62 0 0" quat="0 0 0 1">
      <geom class="carcass" name="side_l" pos="-0.2 0.21 0.505" size="0.2 0.01 0.505"/>
      <geom class="carcass" name="side_r" pos="-0.2 -0.21 0.505" size="0.2 0.01 0.505"/>
      <geom class="carcass" name="back" pos="-0.39 0 0.505" size="0.01 0.2 0.505"/>
      <geom class="carcass" name="top" pos="-0.2 0 1.0" size="0.2 0.22 0.01"/>
      <geom class="carcass" name="plinth" pos="-0.2 0 0.2" size="0.2 0.2 0.2"/>
      <geom class="carcass" name="shelf01" pos="-0.21 0 0.6" size="0.19 0.2 0.004"/>
      <geom class="carcass" name="shelf12" pos="-0.21 0 0.8" size="0.19 0.2 0.004"/>
      <body name="drawer0" pos="0 0 0.5">
        <joint name="drawer0_slide" type="slide" axis="1 0 0" range="0 0.30" damping="4" frictionloss="1.0" armature="0.05"/>
        <inertial pos="-0.18 0 -0.04" mass="1.2" diaginertia="0.02 0.02 0.02"/>
        <geom name="drawer0_front" type="box" pos="-0.01 0 0" size="0.01 0.195 0.088" rgba="0.72 0.62 0.48 1"/>
        <geom name="drawer0_post_l" type="box" pos="0.03 0.065 0" size="0.03 0.006 0.007" rgba="0.6 0.6 0.62 1"/>
        <geom name="drawer0_post_r" type="box" pos="0.03 -0.065 0" size="0.03 0.006 0.007" rgba="0.6 0.6 0.62 1"/>
        <geom name="drawer0_handle" type="capsule" fromto="0.06 -0.075 0 0.06 0.075 0" size="0.011" rgba="0.6 0.6 0.62 1"/>
        <geom class="visual" type="box" pos="-0.2 0 -0.08" size="0.18 0.185 0.005" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.2 0.18 -0.03" size="0.18 0.005 0.05" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.2 -0.18 -0.03" size="0.18 0.005 0.05" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.375 0 -0.03" size="0.005 0.185 0.05" rgba="0.6 0.5 0.38 1"/>
      </body>
      <body name="drawer1" pos="0 0 0.7">
        <joint name="drawer1_slide" type="slide" axis="1 0 0" range="0 0.30" damping="4" frictionloss="1.0" armature="0.05"/>
        <inertial pos="-0.18 0 -0.04" mass="1.2" diaginertia="0.02 0.02 0.02"/>
        <geom name="drawer1_front" type="box" pos="-0.01 0 0" size="0.01 0.195 0.088" rgba="0.72 0.62 0.48 1"/>
        <geom name="drawer1_post_l" type="box" pos="0.03 0.065 0" size="0.03 0.006 0.007" rgba="0.6 0.6 0.62 1"/>
        <geom name="drawer1_post_r" type="box" pos="0.03 -0.065 0" size="0.03 0.006 0.007" rgba="0.6 0.6 0.62 1"/>
        <geom name="drawer1_handle" type="capsule" fromto="0.06 -0.075 0 0.06 0.075 0" size="0.011" rgba="0.6 0.6 0.62 1"/>
        <geom class="visual" type="box" pos="-0.2 0 -0.08" size="0.18 0.185 0.005" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.2 0.18 -0.03" size="0.18 0.005 0.05" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.2 -0.18 -0.03" size="0.18 0.005 0.05" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.375 0 -0.03" size="0.005 0.185 0.05" rgba="0.6 0.5 0.38 1"/>
      </body>
      <body name="drawer2" pos="0 0 0.9">
        <joint name="drawer2_slide" type="slide" axis="1 0 0" range="0 0.30" damping="4" frictionloss="1.0" armature="0.05"/>
        <inertial pos="-0.18 0 -0.04" mass="1.2" diaginertia="0.02 0.02 0.02"/>
        <geom name="drawer2_front" type="box" pos="-0.01 0 0" size="0.01 0.195 0.088" rgba="0.72 0.62 0.48 1"/>
        <geom name="drawer2_post_l" type="box" pos="0.03 0.065 0" size="0.03 0.006 0.007" rgba="0.6 0.6 0.62 1"/>
        <geom name="drawer2_post_r" type="box" pos="0.03 -0.065 0" size="0.03 0.006 0.007" rgba="0.6 0.6 0.62 1"/>
        <geom name="drawer2_handle" type="capsule" fromto="0.06 -0.075 0 0.06 0.075 0" size="0.011" rgba="0.6 0.6 0.62 1"/>
        <geom class="visual" type="box" pos="-0.2 0 -0.08" size="0.18 0.185 0.005" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.2 0.18 -0.03" size="0.18 0.005 0.05" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.2 -0.18 -0.03" size="0.18 0.005 0.05" rgba="0.6 0.5 0.38 1"/>
        <geom class="visual" type="box" pos="-0.375 0 -0.03" size="0.005 0.185 0.05" rgba="0.6 0.5 0.38 1"/>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="drawer0" body2="cabinet"/>
    <exclude body1="drawer1" body2="cabinet"/>
    <exclude body1="drawer2" body2="cabinet"/>
    <exclude body1="drawer0" body2="drawer1"/>
    <exclude body1="drawer1" body2="drawer2"/>
    <exclude body1="drawer0" body2="drawer2"/>
    <exclude body1="drawer0" body2="world"/>
    <exclude body1="drawer1" body2="world"/>
    <exclude body1="drawer2" body2="world"/>
  </contact>
</mujoco>
