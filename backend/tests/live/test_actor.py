"""The live session actor on a real MuJoCo task: bad input, lost tracking, coalescing, commands."""

from __future__ import annotations

import numpy as np
import pytest
from live_testing import frozen_frame, state_of

from vrdagger.live.envelope import KIND_BINARY, envelope
from vrdagger.protocol import frames
from vrdagger.protocol.frames import Command, StateFlag


@pytest.mark.parametrize(
    "bad, code",
    [
        (b"VD\x01\x10" + bytes(100), frames.ErrorCode.MALFORMED),  # wrong size
        (b"VD\x09\x10" + bytes(1436), frames.ErrorCode.UNSUPPORTED_VERSION),
        (b"VD\x01\x55" + bytes(12), frames.ErrorCode.UNKNOWN_TYPE),
        (bytes(70_000), frames.ErrorCode.TOO_LARGE),
    ],
)
def test_bad_frames_get_an_error_frame_and_a_count_and_the_session_goes_on(make_actor, bad, code):
    actor, episodes, clock = make_actor(task="valve")
    make = frozen_frame(actor)
    actor.on_message(make(0))
    actor.tick()
    out = actor.on_envelope(envelope(KIND_BINARY, bad))
    header, error = frames.decode_server_frame(out[0][0])
    assert isinstance(error, frames.ErrorBody)
    err, message = error
    assert header.type == frames.FrameType.ERROR and err == code and message
    actor.on_message(make(1))
    state = state_of(actor.tick())
    assert state.errors == 1 and state.recorded == 2 and state.flags & StateFlag.RECORDING


def test_nan_and_far_away_joints_hold_the_last_pose(make_actor):
    actor, episodes, clock = make_actor(task="valve")
    make = frozen_frame(actor)
    for k in range(5):
        actor.on_message(make(k))
        actor.tick()
    held_pos = actor.env.ee_pose()[0].copy()
    nan_frame = bytearray(make(5))
    nan_frame[800:804] = np.float32(np.nan).tobytes()
    reply = actor.on_message(bytes(nan_frame))
    assert reply is not None
    error = frames.decode_server_frame(reply)[1]
    assert isinstance(error, frames.ErrorBody) and error.code == frames.ErrorCode.MALFORMED
    far = frames.decode_client_frame(make(6))[1]
    assert isinstance(far, frames.HandFrame)
    far.right[9, :3] += 100.0  # one joint 100 m away: flagged tracked, not a hand
    actor.on_message(frames.encode_hand_frame(far))
    state = state_of(actor.tick())
    assert state.flags & StateFlag.HOLDING and not state.flags & StateFlag.TRACKING
    assert not state.flags & StateFlag.RECORDING and np.isnan(state.alignment_error)
    assert np.linalg.norm(actor.env.ee_pose()[0] - held_pos) < 0.01
    actor.on_message(make(7))
    assert state_of(actor.tick()).flags & StateFlag.RECORDING


def test_input_faster_than_the_control_rate_is_coalesced(make_actor):
    actor, episodes, clock = make_actor(task="valve")
    make = frozen_frame(actor)
    for k in range(9):
        actor.on_message(make(k))
    state = state_of(actor.tick())
    assert state.ack == 8 and actor.metrics.coalesced == 8 and len(episodes[0].steps) == 1


def test_control_commands_pause_record_reset_and_calibrate(make_actor):
    from vrdagger.geometry.rotations import r6_to_mat
    from vrdagger.retarget.synthetic_hand import StreamSample, hand_frame, human_keypoints

    actor, episodes, clock = make_actor(task="valve")
    make = frozen_frame(actor)
    control = iter(range(100))

    def command(cmd, argument=0):
        assert actor.on_message(frames.encode_control(next(control), clock.t, cmd, argument)) is None

    actor.on_message(make(0))
    assert state_of(actor.tick()).flags & StateFlag.RECORDING
    command(Command.PAUSE)
    actor.on_message(make(1))
    state = state_of(actor.tick())
    assert state.flags & StateFlag.ALIGNED and not state.flags & StateFlag.RECORDING
    command(Command.RECORD)
    actor.on_message(make(2))
    assert state_of(actor.tick()).flags & StateFlag.RECORDING
    command(Command.RESET, 7)
    state = state_of(actor.tick())
    assert actor.seed == 7 and episodes[0].status == "interrupted" and len(episodes[0].steps) == 2
    assert state.ack == frames.NO_ACK and state.recorded == 0, "a new episode; the old hand frame is forgotten"
    # an operator whose hand is 1.25x the robot's holds it open: CALIBRATE measures it from the next frames
    obs = actor.env.observe()
    rot, trans = r6_to_mat(obs["ee_pose"][3:]), obs["ee_pose"][:3]
    q_open = np.clip(np.zeros(actor.retargeter.n), actor.retargeter.lower, actor.retargeter.upper)
    joints = human_keypoints(actor.retargeter, q_open, rot, trans, hand_scale=1.25)
    command(Command.CALIBRATE)
    for k in range(actor.config.calibration_frames + 1):
        sample = StreamSample(0.0, joints, True, q_open, rot, trans)
        actor.on_message(frames.encode_hand_frame(hand_frame(sample, 10 + k, clock.t)))
        actor.tick()
        clock.t += 1 / 50
    assert actor.hand.calibration.scale == pytest.approx(1 / 1.25, rel=1e-3)
    assert actor.hand.calibration.samples == actor.config.calibration_frames
