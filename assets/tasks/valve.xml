<!--
  Valve: turn a wall-mounted valve wheel (revolute joint) by a quarter turn.
  World: x away from the operator, y left, z up. The wall's face is the plane x = 0.60.
  The valve mount is a mocap body (its pose is part of the simulation state, sampled per episode);
  its local +z is the valve axis, pointing out of the wall towards the operator. Positive valve angle
  is counter-clockwise as seen by the operator (right-handed about the local +z).
-->
<mujoco model="valve">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal" iterations="10" ls_iterations="5"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0"/>
  </visual>
  <default>
    <geom contype="1" conaffinity="3" condim="3" friction="1 0.01 0.001" group="0"/>
    <default class="visual"><geom contype="0" conaffinity="0" group="1"/></default>
    <default class="wheel"><geom type="capsule" size="0.011" rgba="0.75 0.1 0.1 1" mass="0.04"/></default>
  </default>
  <worldbody>
    <light pos="0 0 2.5" dir="0 0 -1" directional="true" castshadow="false"/>
    <light pos="-1 0 2" dir="1 0 -1" castshadow="false" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.35 0.37 0.4 1" contype="0" conaffinity="0"/>
    <geom name="wall" type="box" pos="0.65 0 1.0" size="0.05 0.8 1.0" rgba="0.8 0.78 0.72 1"/>
    <camera name="external" pos="-0.35 -0.55 1.35" xyaxes="0.85 -0.53 0 0.25 0.4 0.88" fovy="60"/>

    <body name="valve_mount" mocap="true" pos="0.60 0 1.0" xyaxes="0 -1 0 0 0 1">
      <geom name="flange" type="cylinder" pos="0 0 0.004" size="0.05 0.004" rgba="0.4 0.4 0.42 1"/>
      <geom name="stem" type="cylinder" pos="0 0 0.045" size="0.012 0.045" rgba="0.5 0.5 0.52 1"/>
      <body name="valve_wheel" pos="0 0 0.09">
        <joint name="valve_joint" type="hinge" axis="0 0 1" damping="1.0" frictionloss="0.3" armature="0.002"/>
        <geom name="hub" type="cylinder" size="0.02 0.014" rgba="0.6 0.1 0.1 1" mass="0.05"/>
        <!-- three spokes, 120 degrees apart, spoke 0 along local +x -->
        <geom name="spoke0" class="wheel" fromto="0.02 0 0 0.118 0 0"/>
        <geom name="spoke1" class="wheel" fromto="-0.01 0.01732 0 -0.059 0.10219 0"/>
        <geom name="spoke2" class="wheel" fromto="-0.01 -0.01732 0 -0.059 -0.10219 0"/>
        <!-- rim: a regular 12-gon of capsules at radius 0.12 -->
        <geom class="wheel" fromto="0.12 0 0 0.10392 0.06 0"/>
        <geom class="wheel" fromto="0.10392 0.06 0 0.06 0.10392 0"/>
        <geom class="wheel" fromto="0.06 0.10392 0 0 0.12 0"/>
        <geom class="wheel" fromto="0 0.12 0 -0.06 0.10392 0"/>
        <geom class="wheel" fromto="-0.06 0.10392 0 -0.10392 0.06 0"/>
        <geom class="wheel" fromto="-0.10392 0.06 0 -0.12 0 0"/>
        <geom class="wheel" fromto="-0.12 0 0 -0.10392 -0.06 0"/>
        <geom class="wheel" fromto="-0.10392 -0.06 0 -0.06 -0.10392 0"/>
        <geom class="wheel" fromto="-0.06 -0.10392 0 0 -0.12 0"/>
        <geom class="wheel" fromto="0 -0.12 0 0.06 -0.10392 0"/>
        <geom class="wheel" fromto="0.06 -0.10392 0 0.10392 -0.06 0"/>
        <geom class="wheel" fromto="0.10392 -0.06 0 0.12 0 0"/>
        <site name="valve_marker" type="sphere" size="0.012" pos="0.12 0 0.012" rgba="1 1 0 1" group="1"/>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="valve_wheel" body2="world"/>
    <exclude body1="valve_wheel" body2="valve_mount"/>
  </contact>
</mujoco>
