<!--
  XHand-class right hand, 12 actuated joints, built from primitive geoms at human-like proportions.

  Hand frame (body right_hand_base, origin at the wrist): +x distal (towards the fingertips),
  +y radial (towards the thumb), +z dorsal (out of the back of the hand); the palm faces -z.
  Finger flexion is a positive rotation about +y (curls the finger towards the palm).

  Joint ranges follow the XHand1 datasheet: thumb bend 0..1.83, rota1 -0.70..1.75, rota2 0..1.75;
  index abduction +-0.175 and two flexions 0..1.92; middle, ring and pinky two flexions 0..1.92 rad.
  The floating wrist (free joint, mocap weld) is added by the simulator, not here.
-->
<mujoco model="xhand_right">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="xhand">
      <geom contype="2" conaffinity="1" condim="3" friction="1.5 0.02 0.001" solref="0.01 1"
            rgba="0.82 0.82 0.85 1" group="2"/>
      <joint damping="0.05" armature="0.002" frictionloss="0.005"/>
      <position kp="5.0" kv="0.0" forcerange="-2.5 2.5"/>
      <site group="4" rgba="1 0.2 0.2 0.4"/>
      <default class="phalanx"><geom type="capsule" size="0.0095" mass="0.025"/></default>
      <default class="tip"><site type="sphere" size="0.0125"/></default>
      <default class="kp"><site type="sphere" size="0.004"/></default>
    </default>
  </default>

  <worldbody>
    <body name="right_hand_base" childclass="xhand">
      <inertial pos="0.045 0 0" mass="0.8" diaginertia="0.003 0.003 0.003"/>
      <geom name="palm" type="box" pos="0.048 -0.004 0" size="0.048 0.044 0.0135" mass="0"/>
      <geom name="wrist_cuff" type="cylinder" pos="-0.012 0 0" zaxis="1 0 0" size="0.032 0.012" mass="0"
            rgba="0.25 0.25 0.28 1"/>
      <site name="wrist" class="kp" pos="0 0 0"/>
      <site name="palm_center" class="kp" pos="0.05 -0.004 -0.0135"/>
      <camera name="wrist_camera" pos="-0.02 0 -0.036" xyaxes="0 -1 0 0.53 0 0.85" fovy="80"/>

      <!-- thumb: bend (opposition, about -x), rota1 and rota2 (flexions, about the thumb's dorsal-normal) -->
      <body name="thumb_bend_link" pos="0.022 0.030 -0.006">
        <joint name="thumb_bend_joint" axis="-1 0 0" range="0 1.83"/>
        <site name="thumb_cmc" class="kp"/>
        <geom name="thumb_metacarpal" class="phalanx" fromto="0 0 0 0.024 0.032 0" size="0.011"/>
        <body name="thumb_rota1_link" pos="0.024 0.032 0">
          <joint name="thumb_rota_joint1" axis="-0.8 0.6 0" range="-0.70 1.75"/>
          <site name="thumb_mcp" class="kp"/>
          <geom name="thumb_proximal" class="phalanx" fromto="0 0 0 0.0204 0.0272 0"/>
          <body name="thumb_rota2_link" pos="0.0204 0.0272 0">
            <joint name="thumb_rota_joint2" axis="-0.8 0.6 0" range="0 1.75"/>
            <site name="thumb_ip" class="kp"/>
            <geom name="thumb_distal" class="phalanx" fromto="0 0 0 0.0192 0.0256 0" size="0.009"/>
            <site name="thumb_tip" class="tip" pos="0.0204 0.0272 0"/>
          </body>
        </body>
      </body>

      <!-- index: abduction (about +z) then two flexions (about +y) -->
      <body name="index_bend_link" pos="0.096 0.027 0">
        <joint name="index_bend_joint" axis="0 0 1" range="-0.175 0.175"/>
        <inertial pos="0 0 0" mass="0.005" diaginertia="1e-6 1e-6 1e-6"/>
        <body name="index_rota1_link">
          <joint name="index_joint1" axis="0 1 0" range="0 1.92"/>
          <site name="index_mcp" class="kp"/>
          <geom name="index_proximal" class="phalanx" fromto="0 0 0 0.045 0 0"/>
          <body name="index_rota2_link" pos="0.045 0 0">
            <joint name="index_joint2" axis="0 1 0" range="0 1.92"/>
            <site name="index_pip" class="kp"/>
            <geom name="index_distal" class="phalanx" fromto="0 0 0 0.042 0 0" size="0.009"/>
            <site name="index_tip" class="tip" pos="0.045 0 0"/>
          </body>
        </body>
      </body>

      <body name="middle_rota1_link" pos="0.099 0.005 0">
        <joint name="middle_joint1" axis="0 1 0" range="0 1.92"/>
        <site name="middle_mcp" class="kp"/>
        <geom name="middle_proximal" class="phalanx" fromto="0 0 0 0.048 0 0"/>
        <body name="middle_rota2_link" pos="0.048 0 0">
          <joint name="middle_joint2" axis="0 1 0" range="0 1.92"/>
          <site name="middle_pip" class="kp"/>
          <geom name="middle_distal" class="phalanx" fromto="0 0 0 0.045 0 0" size="0.009"/>
          <site name="middle_tip" class="tip" pos="0.048 0 0"/>
        </body>
      </body>

      <body name="ring_rota1_link" pos="0.095 -0.017 0">
        <joint name="ring_joint1" axis="0 1 0" range="0 1.92"/>
        <site name="ring_mcp" class="kp"/>
        <geom name="ring_proximal" class="phalanx" fromto="0 0 0 0.045 0 0"/>
        <body name="ring_rota2_link" pos="0.045 0 0">
          <joint name="ring_joint2" axis="0 1 0" range="0 1.92"/>
          <site name="ring_pip" class="kp"/>
          <geom name="ring_distal" class="phalanx" fromto="0 0 0 0.041 0 0" size="0.009"/>
          <site name="ring_tip" class="tip" pos="0.044 0 0"/>
        </body>
      </body>

      <body name="pinky_rota1_link" pos="0.087 -0.037 0">
        <joint name="pinky_joint1" axis="0 1 0" range="0 1.92"/>
        <site name="pinky_mcp" class="kp"/>
        <geom name="pinky_proximal" class="phalanx" fromto="0 0 0 0.036 0 0" size="0.0085"/>
        <body name="pinky_rota2_link" pos="0.036 0 0">
          <joint name="pinky_joint2" axis="0 1 0" range="0 1.92"/>
          <site name="pinky_pip" class="kp"/>
          <geom name="pinky_distal" class="phalanx" fromto="0 0 0 0.034 0 0" size="0.008"/>
          <site name="pinky_tip" class="tip" pos="0.037 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="right_hand_base" body2="thumb_bend_link"/>
  </contact>

  <actuator>
    <position name="thumb_bend" class="xhand" joint="thumb_bend_joint" ctrlrange="0 1.83"/>
    <position name="thumb_rota1" class="xhand" joint="thumb_rota_joint1" ctrlrange="-0.70 1.75"/>
    <position name="thumb_rota2" class="xhand" joint="thumb_rota_joint2" ctrlrange="0 1.75"/>
    <position name="index_bend" class="xhand" joint="index_bend_joint" ctrlrange="-0.175 0.175"/>
    <position name="index_flex1" class="xhand" joint="index_joint1" ctrlrange="0 1.92"/>
    <position name="index_flex2" class="xhand" joint="index_joint2" ctrlrange="0 1.92"/>
    <position name="middle_flex1" class="xhand" joint="middle_joint1" ctrlrange="0 1.92"/>
    <position name="middle_flex2" class="xhand" joint="middle_joint2" ctrlrange="0 1.92"/>
    <position name="ring_flex1" class="xhand" joint="ring_joint1" ctrlrange="0 1.92"/>
    <position name="ring_flex2" class="xhand" joint="ring_joint2" ctrlrange="0 1.92"/>
    <position name="pinky_flex1" class="xhand" joint="pinky_joint1" ctrlrange="0 1.92"/>
    <position name="pinky_flex2" class="xhand" joint="pinky_joint2" ctrlrange="0 1.92"/>
  </actuator>

  <sensor>
    <touch name="thumb_touch" site="thumb_tip"/>
    <touch name="index_touch" site="index_tip"/>
    <touch name="middle_touch" site="middle_tip"/>
    <touch name="ring_touch" site="ring_tip"/>
    <touch name="pinky_touch" site="pinky_tip"/>
  </sensor>
</mujoco>
