<!--
  Parallel-jaw gripper on a floating wrist. Frame as the hands': +x approach (towards the jaws),
  +y the opening direction of the left jaw, +z dorsal. One position actuator sets the jaw opening
  (each jaw 0..0.045 m from the centre line); the right jaw mirrors the left through a joint equality.
-->
<mujoco model="parallel_gripper">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="gripper">
      <geom contype="2" conaffinity="1" condim="3" friction="1.5 0.02 0.001" solref="0.01 1"
            rgba="0.3 0.32 0.36 1" group="2"/>
      <joint damping="2" armature="0.01"/>
      <site group="4" rgba="1 0.2 0.2 0.4"/>
      <default class="jaw"><geom type="box" size="0.03 0.006 0.012" mass="0.05" rgba="0.75 0.75 0.78 1"/></default>
    </default>
  </default>
  <worldbody>
    <body name="gripper_base" childclass="gripper">
      <inertial pos="0.03 0 0" mass="0.4" diaginertia="0.0005 0.0005 0.0005"/>
      <geom name="housing" type="box" pos="0.03 0 0" size="0.03 0.06 0.02" mass="0"/>
      <geom name="wrist_cuff" type="cylinder" pos="-0.01 0 0" zaxis="1 0 0" size="0.03 0.01" mass="0"/>
      <site name="wrist" type="sphere" size="0.004"/>
      <site name="grasp_center" type="sphere" size="0.004" pos="0.1 0 0"/>
      <camera name="wrist_camera" pos="-0.05 0 0.07" xyaxes="0 -1 0 0.6 0 0.8" fovy="75"/>
      <body name="left_jaw" pos="0.09 0 0">
        <joint name="left_jaw_joint" type="slide" axis="0 1 0" range="0 0.045"/>
        <geom name="left_pad" class="jaw" pos="0 0.006 0"/>
        <site name="left_tip" type="box" size="0.03 0.008 0.014" pos="0 0.002 0"/>
      </body>
      <body name="right_jaw" pos="0.09 0 0">
        <joint name="right_jaw_joint" type="slide" axis="0 -1 0" range="0 0.045"/>
        <geom name="right_pad" class="jaw" pos="0 -0.006 0"/>
        <site name="right_tip" type="box" size="0.03 0.008 0.014" pos="0 -0.002 0"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="right_jaw_joint" joint2="left_jaw_joint" polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>
  <actuator>
    <position name="jaw" class="gripper" joint="left_jaw_joint" kp="1500" ctrlrange="0 0.045" forcerange="-30 30"/>
  </actuator>
  <sensor>
    <touch name="left_touch" site="left_tip"/>
    <touch name="right_touch" site="right_tip"/>
  </sensor>
</mujoco>
