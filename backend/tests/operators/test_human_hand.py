import numpy as np

from vrdagger.geometry.rotations import axis_angle_to_mat, quat_to_mat
from vrdagger.operators.human_hand import HumanHandModel, from_xhand, hand_joints_local, keypoints_for_command
from vrdagger.protocol.frames import HAND_JOINTS
from vrdagger.sim.embodiment import WEBXR_JOINTS

TIP = {name: i for i, name in enumerate(WEBXR_JOINTS)}


def test_layout_matches_the_protocol():
    assert WEBXR_JOINTS == HAND_JOINTS and len(WEBXR_JOINTS) == 25


def test_open_hand_geometry_and_webxr_axes():
    pos, rot = hand_joints_local(from_xhand(np.zeros(12)))
    middle_tip = pos[TIP["middle-finger-tip"]]
    assert 0.17 < middle_tip[0] < 0.22 and abs(middle_tip[2]) < 1e-9  # straight finger, hand length ~19 cm
    r = rot[TIP["index-finger-phalanx-proximal"]]
    assert np.allclose(-r[:, 2], [1, 0, 0]) and np.allclose(r[:, 1], [0, 0, 1])  # -Z along the bone, +Y dorsal
    assert pos[TIP["thumb-tip"]][1] > 0.05  # right hand: the thumb is on +y (radial)


def test_flexion_curls_towards_the_palm_and_scale_applies():
    open_, _ = hand_joints_local(from_xhand(np.zeros(12)))
    fist, _ = hand_joints_local(from_xhand(np.r_[0.3, 0, 0, 0, np.full(8, 1.5)]))
    i = TIP["index-finger-tip"]
    assert fist[i][2] < -0.03 and fist[i][0] < open_[i][0]
    big, _ = hand_joints_local(from_xhand(np.zeros(12)), HumanHandModel(scale=1.1))
    assert np.allclose(big, 1.1 * open_)


def test_world_poses_follow_the_wrist():
    rot = axis_angle_to_mat(np.array([0, 0, 1.0]), 0.5)
    kp = keypoints_for_command("xhand_right", np.zeros(12), np.array([1.0, 2.0, 3.0]), rot)
    local, lrot = hand_joints_local(from_xhand(np.zeros(12)))
    assert np.allclose(kp[:, :3], np.array([1.0, 2.0, 3.0]) + local @ rot.T)
    assert np.allclose(quat_to_mat(kp[5, 3:]), rot @ lrot[5])
    assert keypoints_for_command("parallel_gripper", np.array([0.02]), np.zeros(3), np.eye(3)).shape == (25, 7)
