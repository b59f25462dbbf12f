"""Helpers of the live tests: a settable clock, hand frames on the robot's pose, the STATE frame of a tick, a
session row."""

from __future__ import annotations

from typing import cast

import numpy as np

from vrdagger.geometry.rotations import r6_to_mat
from vrdagger.protocol import frames
from vrdagger.retarget.synthetic_hand import StreamSample, hand_frame, human_keypoints


class FakeClock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def operator_session(database, scene_id: str = "valve") -> str:
    """An `operator_sessions` row, as POST /api/sessions creates it; its id."""
    from vrdagger.data.models import OperatorSession

    with database.session() as db:
        row = OperatorSession(scene_id=scene_id)
        db.add(row)
        db.flush()
        return row.id


def state_of(out) -> frames.StateFrame:
    """The STATE frame among a tick's frames."""
    for frame, _ in out:
        header, payload = frames.decode_server_frame(frame)
        if header.type == frames.FrameType.STATE:
            return cast(frames.StateFrame, payload)
    raise AssertionError("no STATE frame")


def frozen_frame(actor):
    """Frames relative to the robot's initial pose (captured once), so drift is not followed by construction."""
    obs = actor.env.observe()
    q, p, rot = obs["hand_qpos"].copy(), obs["ee_pose"][:3].copy(), r6_to_mat(obs["ee_pose"][3:])

    def make(seq, offset=(0, 0, 0), tracked=True, buttons=0):
        trans = p + np.asarray(offset, float)
        sample = StreamSample(0.0, human_keypoints(actor.retargeter, q, rot, trans), tracked, q, rot, trans)
        return frames.encode_hand_frame(hand_frame(sample, seq, seq / 90, buttons=buttons))

    return make
