"""intervention: the policy drives, the operator takes over and hands back; segments say who acted."""

from __future__ import annotations

from typing import cast

from live_testing import frozen_frame, state_of

from vrdagger.protocol import frames
from vrdagger.protocol.frames import Command, StateFlag


def test_intervention_operator_takes_over_and_hands_back(make_actor):
    actor, episodes, clock = make_actor(task="valve", mode="intervention")
    make = frozen_frame(actor)
    actor.on_message(make(0))
    assert not state_of(actor.tick()).flags & StateFlag.OPERATOR
    actor.on_message(make(1, buttons=8))  # takeover button (rising edge)
    assert state_of(actor.tick()).flags & StateFlag.OPERATOR
    actor.on_message(make(2, buttons=0))
    actor.tick()
    actor.on_message(frames.encode_control(0, 1.0, Command.HAND_BACK))
    actor.on_message(make(3))
    assert not state_of(actor.tick()).flags & StateFlag.OPERATOR
    assert [s["actor"] for s in episodes[0].segments] == ["policy", "human", "policy"]


def test_segments_are_labelled_by_who_acts_from_the_step_the_operator_took_over_at(make_actor):
    """TAKE_OVER opens a "human" / "intervention" segment at the next recorded step, HAND_BACK a "policy" one; a
    held left-hand pinch toggles the same way as the button."""
    actor, episodes, clock = make_actor(task="valve", mode="intervention", pinch_hold_s=0.1)
    make = frozen_frame(actor)
    for k in range(3):  # the policy (none trained: the robot holds) drives and is recorded
        actor.on_message(make(k))
        actor.tick()
    actor.on_message(frames.encode_control(0, 1.0, Command.TAKE_OVER))
    for k in range(3, 5):
        actor.on_message(make(k))
        assert state_of(actor.tick()).flags & StateFlag.OPERATOR
    pinch = cast(frames.HandFrame, frames.decode_client_frame(make(5))[1])
    pinch.left_tracked, pinch.left = True, pinch.right.copy()
    pinch.left[4, :3] = pinch.left[9, :3]  # thumb tip on index tip
    state = None
    for k in range(5, 12):  # held for 0.14 s at 50 Hz: control goes back to the policy once
        pinch.seq = k
        actor.on_message(frames.encode_hand_frame(pinch))
        state = state_of(actor.tick())
        clock.t += 1 / 50
    assert state is not None and not state.flags & StateFlag.OPERATOR
    segments = [(s["actor"], s["label"], s["start_step"], s["takeover_step"]) for s in episodes[0].segments]
    assert segments[:2] == [("policy", "policy", 0, None), ("human", "intervention", 3, 3)]
    assert segments[2][:2] == ("policy", "policy") and len(segments) == 3
    assert episodes[0].meta["kind"] == "intervention"
