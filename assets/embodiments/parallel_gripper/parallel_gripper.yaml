name: parallel_gripper
description: Parallel-jaw gripper, one actuated opening (m), jaws mirrored by a joint equality
mjcf: parallel_gripper.xml
side: right
root_body: gripper_base
wrist_camera: wrist_camera
frame: {distal: [1, 0, 0], dorsal: [0, 0, 1]}
joints:
  - {name: left_jaw_joint, actuator: jaw, range: [0.0, 0.045], default: 0.045}
fingertips:
  left: left_tip
  right: right_tip
touch_sensors: [left_touch, right_touch]
# a pinch: thumb tip to one jaw, index tip to the other
keypoints:
  wrist: wrist
  thumb-tip: right_tip
  index-finger-tip: left_tip
anchors: [wrist]
