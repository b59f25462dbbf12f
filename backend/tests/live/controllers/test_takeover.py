"""takeover: the recorded state restored, the clock stopped until the operator aligns, the correction recorded."""

from __future__ import annotations

import pytest
from live_testing import frozen_frame, state_of

from vrdagger.protocol.frames import Phase, StateFlag


def test_takeover_restores_the_state_waits_for_alignment_then_records_to_the_end(make_actor):
    source, _, _ = make_actor(task="valve")
    for _ in range(10):
        source.env.step(source.env.hold_action(), wrist_mode="delta")
    saved = source.env.get_state()
    actor, episodes, clock = make_actor(
        task="valve", mode="takeover", takeover_state=saved.vector.tolist(), time_limit=0.5
    )
    assert actor.env.time == pytest.approx(saved.vector[0])
    make = frozen_frame(actor)
    state = state_of(actor.tick())
    assert state.phase == Phase.ALIGNING and actor.env.time == pytest.approx(saved.vector[0])
    actor.on_message(make(0, (0, 0.3, 0)))  # far from the ghost hand: still aligning, robot held
    state = state_of(actor.tick())
    assert state.phase == Phase.ALIGNING and state.recorded == 0
    assert actor.env.time == pytest.approx(saved.vector[0]), "the clock stays stopped until the hand matches"
    for k in range(1, 40):
        actor.on_message(make(k))
        state = state_of(actor.tick())
    assert state.phase == Phase.DONE and state.flags & StateFlag.DONE
    assert episodes[0].status == "finalised" and episodes[0].meta["kind"] == "correction"
    assert episodes[0].segments[0]["label"] == "correction"
