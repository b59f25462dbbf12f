"""A plain scene (task=None) streams its moving bodies; hand frames are taken, nothing is driven or recorded."""

from __future__ import annotations

from typing import cast

import numpy as np
import pytest

from vrdagger.live.config import LiveConfig
from vrdagger.live.envelope import KIND_HELLO, envelope
from vrdagger.live.scene_stream import SceneStream
from vrdagger.protocol import frames


def test_hello_then_poses_one_control_period_apart_and_hand_frames_counted():
    stream = SceneStream("s", LiveConfig(task=None, scene_id="tabletop"))
    [(hello_frame, droppable)] = stream.on_envelope(envelope(KIND_HELLO))
    header, payload = frames.decode_server_frame(hello_frame)
    hello = cast(dict, payload)
    assert header.type == frames.FrameType.HELLO and not droppable
    assert hello["task"] is None and hello["embodiment"] is None and hello["fingers"] == []
    assert hello["scene_id"] == "tabletop" and hello["bodies"] == stream.bodies
    times, hand = [], hello["bodies"].index("hand")
    positions = []
    for _ in range(10):
        [(frame, droppable)] = stream.tick()
        header, poses = frames.decode_server_frame(frame)
        assert header.type == frames.FrameType.POSES and droppable
        times.append(header.time)
        positions.append(cast(np.ndarray, poses)[hand, :3].copy())
    np.testing.assert_allclose(np.diff(times), 1 / stream.rate_hz, atol=stream.model.opt.timestep)
    assert np.linalg.norm(positions[-1] - positions[0]) > 0, "the scene's scripted motion moves the hand"
    assert (
        stream.on_message(
            frames.encode_hand_frame(
                frames.HandFrame(seq=0, time=0.0, left_tracked=False, right_tracked=True, head_tracked=True)
            )
        )
        is None
    )
    assert stream.on_message(frames.encode_control(0, 0.0, frames.Command.RESET)) is None  # nothing to reset
    stats = stream.stats()
    assert stats["ticks"] == 10 and stats["hand_frames"] == 1 and stats["recorded_steps"] == 0
    assert stream.latest_hand is not None and stream.latest_hand.right_tracked


def test_a_scene_stream_needs_a_scene():
    with pytest.raises(ValueError, match="needs a task or a scene_id"):
        SceneStream("s", LiveConfig(task=None))
