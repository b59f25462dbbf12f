from __future__ import annotations

import numpy as np
import pytest

from vrdagger.geometry.rotations import r6_to_mat
from vrdagger.live.actor import LiveConfig, LiveSessionActor
from vrdagger.live.recording import memory_recorder_factory
from vrdagger.protocol import frames
from vrdagger.retarget.synthetic_hand import StreamSample, hand_frame, human_keypoints


class FakeClock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


@pytest.fixture
def make_actor():
    def make(**overrides):
        episodes = []
        clock = FakeClock()
        actor = LiveSessionActor("test", LiveConfig(**overrides), recorder_factory=memory_recorder_factory(episodes),
                                 clock=clock)
        return actor, episodes, clock
    return make


def robot_hand_frame(actor, seq, offset=(0.0, 0.0, 0.0), tracked=True, buttons=0):
    """A hand frame whose keypoints sit on the robot hand as simulated, shifted by `offset` (m)."""
    obs = actor.env.observe()
    q = obs["hand_qpos"]
    trans = obs["ee_pose"][:3] + np.asarray(offset)
    rot = r6_to_mat(obs["ee_pose"][3:])
    joints = human_keypoints(actor.retargeter, q, rot, trans)
    sample = StreamSample(0.0, joints, tracked, q, rot, trans)
    return frames.encode_hand_frame(hand_frame(sample, seq, seq / 90, buttons=buttons))
