"""The live session actor on a real MuJoCo task: alignment gate, bad input, lost tracking, modes."""

from __future__ import annotations

import numpy as np
import pytest

from vrdagger.protocol import frames
from vrdagger.protocol.frames import Command, Phase, StateFlag


def _state(out):
    for frame, _ in out:
        header, payload = frames.decode_server_frame(frame)
        if header.type == frames.FrameType.STATE:
            return payload
    raise AssertionError("no STATE frame")


def _frozen_frame(actor):
    """Frames relative to the robot's initial pose (captured once), so drift is not followed by construction."""
    from vrdagger.geometry.rotations import r6_to_mat
    from vrdagger.retarget.synthetic_hand import StreamSample, hand_frame, human_keypoints

    obs = actor.env.observe()
    q, p, rot = obs["hand_qpos"].copy(), obs["ee_pose"][:3].copy(), r6_to_mat(obs["ee_pose"][3:])

    def make(seq, offset=(0, 0, 0), tracked=True, buttons=0):
        trans = p + np.asarray(offset, float)
        sample = StreamSample(0.0, human_keypoints(actor.retargeter, q, rot, trans), tracked, q, rot, trans)
        return frames.encode_hand_frame(hand_frame(sample, seq, seq / 90, buttons=buttons))
    return make


def test_alignment_gate_pauses_recording_while_red_and_resumes(make_actor):
    actor, episodes, clock = make_actor(task="valve")
    make = _frozen_frame(actor)
    # up and out of the workspace (z <= 1.6 m): the clipped robot falls behind by more than tau, then back
    offsets = [0.0] * 20 + list(np.linspace(0, 0.9, 60)) + [0.9] * 20 + list(np.linspace(0.9, 0, 60)) + [0.0] * 20
    states = []
    for k, dz in enumerate(offsets):
        actor.on_message(make(k, (0, 0, dz)))
        states.append(_state(actor.tick()))
        clock.t += 1 / 50
    ok = np.array([bool(s.flags & StateFlag.ALIGNED) for s in states])
    rec = np.array([bool(s.flags & StateFlag.RECORDING) for s in states])
    errors = np.array([s.alignment_error for s in states])
    assert ok[:20].all() and not ok.all(), "starts green, goes red"
    red = np.flatnonzero(~ok)
    assert errors[red].min() > 0.15 and errors[ok].max() <= 0.15
    assert not rec[~ok].any(), "no frame recorded while red"
    assert rec[red[-1] + 1:].all(), "recording resumes once back under tau"
    steps = episodes[0].steps
    assert len(steps) == int(rec.sum()) == states[-1].recorded
    assert all(s.aligned and s.alignment_error <= 0.15 for s in steps)
    assert actor.recorded_while_red == 0


@pytest.mark.parametrize("bad, code", [
    (b"VD\x01\x10" + bytes(100), frames.ErrorCode.MALFORMED),  # wrong size
    (b"VD\x09\x10" + bytes(1436), frames.ErrorCode.UNSUPPORTED_VERSION),
    (b"VD\x01\x55" + bytes(12), frames.ErrorCode.UNKNOWN_TYPE),
    (bytes(70_000), frames.ErrorCode.TOO_LARGE),
])
def test_bad_frames_get_an_error_frame_and_a_count_and_the_session_goes_on(make_actor, bad, code):
    actor, episodes, clock = make_actor(task="valve")
    make = _frozen_frame(actor)
    actor.on_message(make(0))
    actor.tick()
    from vrdagger.live.actor import KIND_BINARY, envelope

    out = actor.on_envelope(envelope(KIND_BINARY, bad))
    header, (err, message) = frames.decode_server_frame(out[0][0])
    assert header.type == frames.FrameType.ERROR and err == code and message
    actor.on_message(make(1))
    state = _state(actor.tick())
    assert state.errors == 1 and state.recorded == 2 and state.flags & StateFlag.RECORDING


def test_nan_and_far_away_joints_hold_the_last_pose(make_actor):
    actor, episodes, clock = make_actor(task="valve")
    make = _frozen_frame(actor)
    for k in range(5):
        actor.on_message(make(k))
        actor.tick()
    held_pos = actor.env.ee_pose()[0].copy()
    nan_frame = bytearray(make(5))
    nan_frame[800:804] = np.float32(np.nan).tobytes()
    reply = actor.on_message(bytes(nan_frame))
    assert frames.decode_server_frame(reply)[1][0] == frames.ErrorCode.MALFORMED
    far = frames.decode_client_frame(make(6))[1]
    far.right[9, :3] += 100.0  # one joint 100 m away: flagged tracked, not a hand
    actor.on_message(frames.encode_hand_frame(far))
    state = _state(actor.tick())
    assert state.flags & StateFlag.HOLDING and not state.flags & StateFlag.TRACKING
    assert not state.flags & StateFlag.RECORDING and np.isnan(state.alignment_error)
    assert np.linalg.norm(actor.env.ee_pose()[0] - held_pos) < 0.01
    actor.on_message(make(7))
    assert _state(actor.tick()).flags & StateFlag.RECORDING


def test_input_faster_than_the_control_rate_is_coalesced(make_actor):
    actor, episodes, clock = make_actor(task="valve")
    make = _frozen_frame(actor)
    for k in range(9):
        actor.on_message(make(k))
    state = _state(actor.tick())
    assert state.ack == 8 and actor.coalesced == 8 and len(episodes[0].steps) == 1


def test_teleop_holds_the_robot_until_the_hand_matches_it_then_drives_from_that_tick(make_actor):
    """No jump to wherever the operator's hand happens to be when the episode starts (and again after RESET)."""
    actor, episodes, clock = make_actor(task="valve")
    make = _frozen_frame(actor)
    start = actor.env.observe()["ee_pose"][:3].copy()
    for k in range(10):  # 30 cm beside the robot hand: the robot holds (the physics runs), nothing is recorded
        actor.on_message(make(k, (0, 0.3, 0)))
        state = _state(actor.tick())
        assert state.phase == Phase.ALIGNING and state.recorded == 0 and not state.flags & StateFlag.ALIGNED
    assert np.linalg.norm(actor.env.observe()["ee_pose"][:3] - start) < 2e-3 and actor.env.time > 0
    actor.on_message(make(10))  # on the robot hand: control and recording start on this very tick
    state = _state(actor.tick())
    assert state.phase == Phase.ACTIVE and state.recorded == 1
    before = actor.env.observe()["ee_pose"][:3].copy()
    actor.on_message(make(11, (0, 0.3, 0)))  # once driving, the hand is followed wherever it goes
    state = _state(actor.tick())
    moved = actor.env.observe()["ee_pose"][:3] - before
    assert state.phase == Phase.ACTIVE and moved[1] > 0.1
    actor.on_message(frames.encode_control(12, 1.0, Command.RESET, 5))
    assert _state(actor.tick()).phase == Phase.ALIGNING  # a new episode: align again
    free, _, _ = make_actor(task="valve", align_to_start=False)
    assert _state(free.tick()).phase == Phase.ACTIVE


def test_takeover_restores_the_state_waits_for_alignment_then_records_to_the_end(make_actor):
    source, _, _ = make_actor(task="valve")
    for _ in range(10):
        source.env.step(source.env.hold_action(), wrist_mode="delta")
    saved = source.env.get_state()
    actor, episodes, clock = make_actor(task="valve", mode="takeover", takeover_state=saved.vector.tolist(),
                                        time_limit=0.5)
    assert actor.env.time == pytest.approx(saved.vector[0])
    make = _frozen_frame(actor)
    state = _state(actor.tick())
    assert state.phase == Phase.ALIGNING and actor.env.time == pytest.approx(saved.vector[0])
    actor.on_message(make(0, (0, 0.3, 0)))  # far from the ghost hand: still aligning, robot held
    assert _state(actor.tick()).phase == Phase.ALIGNING
    for k in range(1, 40):
        actor.on_message(make(k))
        state = _state(actor.tick())
    assert state.phase == Phase.DONE and state.flags & StateFlag.DONE
    assert episodes[0].status == "finalised" and episodes[0].meta["kind"] == "correction"
    assert episodes[0].segments[0]["label"] == "correction"


def test_intervention_operator_takes_over_and_hands_back(make_actor):
    actor, episodes, clock = make_actor(task="valve", mode="intervention")
    make = _frozen_frame(actor)
    actor.on_message(make(0))
    assert not _state(actor.tick()).flags & StateFlag.OPERATOR
    actor.on_message(make(1, buttons=8))  # takeover button (rising edge)
    assert _state(actor.tick()).flags & StateFlag.OPERATOR
    actor.on_message(make(2, buttons=0))
    actor.tick()
    actor.on_message(frames.encode_control(0, 1.0, Command.HAND_BACK))
    actor.on_message(make(3))
    assert not _state(actor.tick()).flags & StateFlag.OPERATOR
    assert [s["actor"] for s in episodes[0].segments] == ["policy", "human", "policy"]


def test_control_commands_pause_record_reset_and_calibrate(make_actor):
    from vrdagger.geometry.rotations import r6_to_mat
    from vrdagger.retarget.synthetic_hand import StreamSample, hand_frame, human_keypoints

    actor, episodes, clock = make_actor(task="valve")
    make = _frozen_frame(actor)
    control = iter(range(100))

    def command(cmd, argument=0):
        assert actor.on_message(frames.encode_control(next(control), clock.t, cmd, argument)) is None

    actor.on_message(make(0))
    assert _state(actor.tick()).flags & StateFlag.RECORDING
    command(Command.PAUSE)
    actor.on_message(make(1))
    state = _state(actor.tick())
    assert state.flags & StateFlag.ALIGNED and not state.flags & StateFlag.RECORDING
    command(Command.RECORD)
    actor.on_message(make(2))
    assert _state(actor.tick()).flags & StateFlag.RECORDING
    command(Command.RESET, 7)
    state = _state(actor.tick())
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
    assert actor.calibration.scale == pytest.approx(1 / 1.25, rel=1e-3)
    assert actor.calibration.samples == actor.config.calibration_frames


def test_store_recording_runs_off_the_control_step_and_discard_marks_the_episode(tmp_path):
    """Through the data package's store and a real SQLite database: the episode is written on a background
    thread, DISCARD ends it as discarded, and a later episode is finalised with its steps."""
    from vrdagger.data.database import Database
    from vrdagger.data.migrate import upgrade
    from vrdagger.data.models import Episode
    from vrdagger.live.actor import LiveConfig, LiveSessionActor
    from vrdagger.live.recording import store_recorder_factory

    url = f"sqlite:///{tmp_path / 'db.sqlite'}"
    upgrade(url)
    database = Database(url)
    class Clock:
        t = 1000.0

        def __call__(self):
            return self.t

    clock = Clock()
    actor = LiveSessionActor("store", LiveConfig(task="valve"), clock=clock,
                             recorder_factory=store_recorder_factory(tmp_path / "data", database))
    make = _frozen_frame(actor)
    for k in range(5):
        actor.on_message(make(k))
        assert _state(actor.tick()).flags & StateFlag.RECORDING
        clock.t += 1 / 50
    actor.on_message(frames.encode_control(0, clock.t, Command.DISCARD))
    actor.on_message(make(5))
    actor.tick()  # the DISCARD applies first; this step opens a new episode
    for k in range(6, 9):
        actor.on_message(make(k))
        actor.tick()
    actor.close()
    assert actor.record_failures == 0
    with database.session() as db:
        rows = sorted(db.query(Episode).all(), key=lambda e: e.n_steps)
    assert [(r.discarded, r.status) for r in rows] == [(False, "interrupted"), (True, "interrupted")]
    assert [r.n_steps for r in rows] == [4, 5]
    database.dispose()
