<!--
  Pan: grasp a pan by its handle from a cluttered table and place it on the target burner.
  World: x away from the operator, y left, z up; table top at z = 0.75. The pan's body frame has its origin
  at the centre of the base (base bottom 6 mm below) and the handle along local +x. Two burners (visual
  discs) sit on the far half of the table; the mocap body "target_marker" rings the target burner.
  Clutter (three fixed obstacles, mocap bodies so their poses are state) is scattered by the task's sampler away from the pan and the burners.
-->
<mujoco model="pan">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal" iterations="10" ls_iterations="5"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0"/>
  </visual>
  <default>
    <geom contype="1" conaffinity="3" condim="3" friction="1 0.01 0.001" group="0"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="1"/></default>
    <default class="pan"><geom rgba="0.15 0.15 0.17 1" friction="1.2 0.02 0.001" contype="5" conaffinity="7"/></default>
  </default>
  <worldbody>
    <light pos="0 0 2.5" dir="0 0 -1" directional="true" castshadow="false"/>
    <light pos="-1 0 2" dir="1 0 -1" castshadow="false" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.35 0.37 0.4 1" contype="4" conaffinity="4"/>
    <camera name="external" pos="-0.3 -0.55 1.45" xyaxes="0.85 -0.53 0 0.35 0.56 0.75" fovy="60"/>
    <body name="table">
      <geom name="table_top" type="box" pos="0.45 0 0.725" size="0.4 0.5 0.025" rgba="0.62 0.5 0.36 1"/>
      <geom class="visual" type="box" pos="0.1 0.45 0.35" size="0.025 0.025 0.35" rgba="0.45 0.35 0.25 1"/>
      <geom class="visual" type="box" pos="0.8 0.45 0.35" size="0.025 0.025 0.35" rgba="0.45 0.35 0.25 1"/>
      <geom class="visual" type="box" pos="0.1 -0.45 0.35" size="0.025 0.025 0.35" rgba="0.45 0.35 0.25 1"/>
      <geom class="visual" type="box" pos="0.8 -0.45 0.35" size="0.025 0.025 0.35" rgba="0.45 0.35 0.25 1"/>
      <geom name="burner0" class="visual" type="cylinder" pos="0.60 0.20 0.751" size="0.10 0.001" rgba="0.2 0.2 0.22 1"/>
      <geom name="burner1" class="visual" type="cylinder" pos="0.60 -0.15 0.751" size="0.10 0.001" rgba="0.2 0.2 0.22 1"/>
    </body>
    <body name="target_marker" mocap="true" pos="0.60 0.20 0.7525">
      <geom class="visual" type="cylinder" size="0.115 0.0005" rgba="0.9 0.3 0.05 1"/>
    </body>
    <body name="pan" pos="0.30 0.10 0.756">
      <freejoint name="pan_free"/>
      <geom name="pan_base" class="pan" type="cylinder" size="0.09 0.006" mass="0.09"/>
      <geom name="pan_neck" class="pan" type="capsule" fromto="0.085 0 0.008 0.125 0 0.05" size="0.011" mass="0.01"/>
      <geom name="pan_handle" class="pan" type="box" pos="0.1775 0 0.05" size="0.0525 0.013 0.008" mass="0.03" friction="2.0 0.05 0.001" condim="4"/>
      <geom class="visual" type="box" pos="0.088 0 0.02" size="0.003 0.035 0.018" rgba="0.15 0.15 0.17 1"/>
      <geom class="visual" type="box" pos="-0.088 0 0.02" size="0.003 0.035 0.018" rgba="0.15 0.15 0.17 1"/>
      <geom class="visual" type="box" pos="0 0.088 0.02" size="0.035 0.003 0.018" rgba="0.15 0.15 0.17 1"/>
      <geom class="visual" type="box" pos="0 -0.088 0.02" size="0.035 0.003 0.018" rgba="0.15 0.15 0.17 1"/>
      <geom class="visual" type="box" pos="0.062 0.062 0.02" size="0.035 0.003 0.018" euler="0 0 -0.785" rgba="0.15 0.15 0.17 1"/>
      <geom class="visual" type="box" pos="-0.062 0.062 0.02" size="0.035 0.003 0.018" euler="0 0 0.785" rgba="0.15 0.15 0.17 1"/>
      <geom class="visual" type="box" pos="0.062 -0.062 0.02" size="0.035 0.003 0.018" euler="0 0 0.785" rgba="0.15 0.15 0.17 1"/>
      <geom class="visual" type="box" pos="-0.062 -0.062 0.02" size="0.035 0.003 0.018" euler="0 0 -0.785" rgba="0.15 0.15 0.17 1"/>
    </body>
    <body name="clutter0" mocap="true" pos="0.2 -0.3 0.79">
      <geom name="clutter0_geom" type="box" size="0.03 0.04 0.04" mass="0.2" rgba="0.2 0.45 0.8 1"/>
    </body>
    <body name="clutter1" mocap="true" pos="0.3 -0.3 0.79">
      <geom name="clutter1_geom" type="cylinder" size="0.033 0.045" mass="0.25" rgba="0.85 0.75 0.2 1"/>
    </body>
    <body name="clutter2" mocap="true" pos="0.4 -0.3 0.775">
      <geom name="clutter2_geom" type="box" size="0.05 0.03 0.025" mass="0.15" rgba="0.3 0.7 0.35 1"/>
    </body>
  </worldbody>
</mujoco>
