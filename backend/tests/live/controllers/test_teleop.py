"""teleop: the robot holds until the operator's hand matches it, then records only while green."""

from __future__ import annotations

import numpy as np
from live_testing import frozen_frame, state_of

from vrdagger.protocol import frames
from vrdagger.protocol.frames import Command, Phase, StateFlag


def test_alignment_gate_pauses_recording_while_red_and_resumes(make_actor):
    actor, episodes, clock = make_actor(task="valve")
    make = frozen_frame(actor)
    # up and out of the workspace (z <= 1.6 m): the clipped robot falls behind by more than tau, then back
    offsets = [0.0] * 20 + list(np.linspace(0, 0.9, 60)) + [0.9] * 20 + list(np.linspace(0.9, 0, 60)) + [0.0] * 20
    states = []
    for k, dz in enumerate(offsets):
        actor.on_message(make(k, (0, 0, dz)))
        states.append(state_of(actor.tick()))
        clock.t += 1 / 50
    ok = np.array([bool(s.flags & StateFlag.ALIGNED) for s in states])
    rec = np.array([bool(s.flags & StateFlag.RECORDING) for s in states])
    errors = np.array([s.alignment_error for s in states])
    assert ok[:20].all() and not ok.all(), "starts green, goes red"
    red = np.flatnonzero(~ok)
    assert errors[red].min() > 0.15 and errors[ok].max() <= 0.15
    assert not rec[~ok].any(), "no frame recorded while red"
    assert rec[red[-1] + 1 :].all(), "recording resumes once back under tau"
    steps = episodes[0].steps
    assert len(steps) == int(rec.sum()) == states[-1].recorded
    assert all(s.aligned and s.alignment_error <= 0.15 for s in steps)
    assert actor.recording.recorded_while_red == 0


def test_teleop_holds_the_robot_until_the_hand_matches_it_then_drives_from_that_tick(make_actor):
    """No jump to wherever the operator's hand happens to be when the episode starts (and again after RESET)."""
    actor, episodes, clock = make_actor(task="valve")
    make = frozen_frame(actor)
    start = actor.env.observe()["ee_pose"][:3].copy()
    for k in range(10):  # 30 cm beside the robot hand: the robot holds (the physics runs), nothing is recorded
        actor.on_message(make(k, (0, 0.3, 0)))
        state = state_of(actor.tick())
        assert state.phase == Phase.ALIGNING and state.recorded == 0 and not state.flags & StateFlag.ALIGNED
    assert np.linalg.norm(actor.env.observe()["ee_pose"][:3] - start) < 2e-3 and actor.env.time > 0
    actor.on_message(make(10))  # on the robot hand: control and recording start on this very tick
    state = state_of(actor.tick())
    assert state.phase == Phase.ACTIVE and state.recorded == 1
    before = actor.env.observe()["ee_pose"][:3].copy()
    actor.on_message(make(11, (0, 0.3, 0)))  # once driving, the hand is followed wherever it goes
    state = state_of(actor.tick())
    moved = actor.env.observe()["ee_pose"][:3] - before
    assert state.phase == Phase.ACTIVE and moved[1] > 0.1
    actor.on_message(frames.encode_control(12, 1.0, Command.RESET, 5))
    assert state_of(actor.tick()).phase == Phase.ALIGNING  # a new episode: align again
    free, _, _ = make_actor(task="valve", align_to_start=False)
    assert state_of(free.tick()).phase == Phase.ACTIVE
