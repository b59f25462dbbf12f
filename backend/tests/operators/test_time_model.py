"""The operator-time model: each part from its documented law, the parts onto CollectionTime's columns."""

from __future__ import annotations

import math

import pytest

from vrdagger.operators import time_model as tm
from vrdagger.operators.time_model import OperatorTime, TimeModel


def test_snippet_review_is_real_time_playback_plus_a_hick_hyman_choice():
    time = TimeModel().snippet_review([2.0, 2.0, 2.0])
    assert time.watching_s == pytest.approx(6.0)
    # four options (three snippets or reject all): 2 bits
    assert time.deciding_s == pytest.approx(tm.SIMPLE_REACTION_S + tm.HICK_SLOPE_S_PER_BIT * 2)
    assert (time.aligning_s, time.correcting_s) == (0.0, 0.0)
    assert TimeModel(playback_rate=2.0).snippet_review([2.0, 2.0, 2.0]).watching_s == pytest.approx(3.0)


def test_hil_review_watches_everything_and_scrubs_only_to_take_over():
    model = TimeModel()
    rejected = model.rollout_review(8.0, took_over=False)
    assert rejected.watching_s == pytest.approx(8.0)
    assert rejected.deciding_s == pytest.approx(model.choice_s(2))
    taken = model.rollout_review(8.0, took_over=True)
    seek = tm.SIMPLE_REACTION_S + tm.FITTS_SLOPE_S_PER_BIT * math.log2(8.0 / tm.SCRUB_PRECISION_S + 1)
    assert taken.deciding_s == pytest.approx(model.choice_s(2) + seek + tm.CONFIRM_REPLAY_S)


def test_choice_and_seek_grow_with_information():
    model = TimeModel()
    assert model.choice_s(1) == pytest.approx(tm.SIMPLE_REACTION_S)  # no choice: a simple reaction
    assert model.choice_s(2) < model.choice_s(4) < model.choice_s(8)
    assert model.choice_s(8) - model.choice_s(4) == pytest.approx(model.choice_s(4) - model.choice_s(2))
    assert model.seek_s(2.0) < model.seek_s(8.0) < model.seek_s(30.0)


def test_takeover_is_the_measured_gate_plus_a_reaction_and_real_time_correction():
    time = TimeModel().takeover(gate_open_s=1.35, correction_steps=110, control_hz=20.0)
    assert time.aligning_s == pytest.approx(1.35 + tm.SIMPLE_REACTION_S)
    assert time.correcting_s == pytest.approx(5.5)
    assert (time.watching_s, time.deciding_s) == (0.0, 0.0)
    assert TimeModel().demonstration(gate_open_s=0.8, steps=120, control_hz=20.0) == OperatorTime(
        aligning_s=0.8 + tm.SIMPLE_REACTION_S, correcting_s=6.0
    )  # BC: no review


def test_parts_map_onto_the_collection_time_columns():
    model = TimeModel()
    sample = model.snippet_review([2.0, 2.0, 2.0]) + model.takeover(1.0, 100, 20.0)
    columns = sample.collection_time_columns()
    assert set(columns) == {"review_s", "alignment_s", "correction_s", "wall_clock_s"}
    assert columns["review_s"] == pytest.approx(sample.watching_s + sample.deciding_s)
    assert (
        columns["wall_clock_s"]
        == pytest.approx(columns["review_s"] + columns["alignment_s"] + columns["correction_s"])
        == pytest.approx(sample.total_s)
    )


def test_the_same_model_charges_hil_more_to_watch_than_corrective_on_a_full_rollout():
    model = TimeModel()  # a property of the protocol, not a tuned number: 8 s of video against 3 x 2 s
    assert model.rollout_review(8.0, took_over=True).review_s > model.snippet_review([2.0] * 3).review_s


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda m: m.snippet_review([]), "at least one snippet"),
        (lambda m: m.snippet_review([2.0, -1.0]), "snippet length must be a non-negative"),
        (lambda m: m.rollout_review(math.nan, took_over=True), "rollout_s"),
        (lambda m: m.takeover(-0.1, 10, 20.0), "gate_open_s"),
        (lambda m: m.takeover(0.5, 10.5, 20.0), "correction_steps"),
        (lambda m: m.takeover(0.5, 10, 0.0), "control_hz must be positive"),
        (lambda m: m.choice_s(0), "at least one option"),
    ],
)
def test_bad_input_is_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call(TimeModel())


def test_bad_constants_are_refused():
    with pytest.raises(ValueError, match="playback_rate must be positive"):
        TimeModel(playback_rate=0.0)
    with pytest.raises(ValueError, match="reaction_s"):
        TimeModel(reaction_s=-0.2)
    with pytest.raises(ValueError, match="watching_s"):
        OperatorTime(watching_s=-1.0)
