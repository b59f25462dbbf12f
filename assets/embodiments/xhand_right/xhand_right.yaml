# Declarative embodiment spec: everything the simulator, the retargeter and `vrdagger hand check` need
# besides the MJCF itself. Names refer to elements of the MJCF file (before the simulator's prefix).
name: xhand_right
description: XHand-class right hand, 12 actuated joints, primitive geoms at human-like proportions
mjcf: xhand_right.xml
side: right
root_body: right_hand_base
wrist_camera: wrist_camera
# hand frame axes in the body frame: distal (towards fingertips) and dorsal (out of the back of the hand)
frame: {distal: [1, 0, 0], dorsal: [0, 0, 1]}
# actuated joints in action order, with the actuator that drives each and its limits (rad)
joints:
  - {name: thumb_bend_joint,  actuator: thumb_bend,   range: [0.0, 1.83],     default: 0.35}
  - {name: thumb_rota_joint1, actuator: thumb_rota1,  range: [-0.70, 1.75],   default: 0.10}
  - {name: thumb_rota_joint2, actuator: thumb_rota2,  range: [0.0, 1.75],     default: 0.10}
  - {name: index_bend_joint,  actuator: index_bend,   range: [-0.175, 0.175], default: 0.0}
  - {name: index_joint1,      actuator: index_flex1,  range: [0.0, 1.92],     default: 0.10}
  - {name: index_joint2,      actuator: index_flex2,  range: [0.0, 1.92],     default: 0.10}
  - {name: middle_joint1,     actuator: middle_flex1, range: [0.0, 1.92],     default: 0.10}
  - {name: middle_joint2,     actuator: middle_flex2, range: [0.0, 1.92],     default: 0.10}
  - {name: ring_joint1,       actuator: ring_flex1,   range: [0.0, 1.92],     default: 0.10}
  - {name: ring_joint2,       actuator: ring_flex2,   range: [0.0, 1.92],     default: 0.10}
  - {name: pinky_joint1,      actuator: pinky_flex1,  range: [0.0, 1.92],     default: 0.10}
  - {name: pinky_joint2,      actuator: pinky_flex2,  range: [0.0, 1.92],     default: 0.10}
# fingertip sites (contact zones; a touch sensor on each), in a fixed finger order
fingertips:
  thumb: thumb_tip
  index: index_tip
  middle: middle_tip
  ring: ring_tip
  pinky: pinky_tip
touch_sensors: [thumb_touch, index_touch, middle_touch, ring_touch, pinky_touch]
# WebXR hand joint -> robot site; joints not listed have no robot counterpart
keypoints:
  wrist: wrist
  thumb-metacarpal: thumb_cmc
  thumb-phalanx-proximal: thumb_mcp
  thumb-phalanx-distal: thumb_ip
  thumb-tip: thumb_tip
  index-finger-phalanx-proximal: index_mcp
  index-finger-phalanx-intermediate: index_pip
  index-finger-tip: index_tip
  middle-finger-phalanx-proximal: middle_mcp
  middle-finger-phalanx-intermediate: middle_pip
  middle-finger-tip: middle_tip
  ring-finger-phalanx-proximal: ring_mcp
  ring-finger-phalanx-intermediate: ring_pip
  ring-finger-tip: ring_tip
  pinky-finger-phalanx-proximal: pinky_mcp
  pinky-finger-phalanx-intermediate: pinky_pip
  pinky-finger-tip: pinky_tip
# anchor keypoints for the absolute-pose term of the retargeting objective
anchors: [wrist, index-finger-phalanx-proximal, pinky-finger-phalanx-proximal]
