"""Scripted experts drive a live session through human keypoints and the retargeter, as a headset would."""

from __future__ import annotations

import numpy as np

from vrdagger.live.config import LiveConfig
from vrdagger.live.keypoint_driver import KeypointDriver
from vrdagger.operators.experts import make_expert
from vrdagger.operators.experts.postures import posture
from vrdagger.operators.human_hand import HumanHandModel, keypoints_for_command


def test_valve_expert_succeeds_through_keypoints_and_the_retargeter():
    hand = HumanHandModel(scale=1.15)  # a larger operator than the model's adult hand: calibration compensates
    driver = KeypointDriver(
        LiveConfig(task="valve", difficulty="default", seed=0, control_hz=50.0, time_limit=8.0, record=False),
        controller_factory=lambda env, seed: make_expert(env, seed=seed),
        keypoints=lambda q, p, rot: keypoints_for_command("xhand_right", q, p, rot, hand),
        open_hand_q=posture("xhand_right", "open"),
    )
    try:
        assert 0.8 < driver.hand_scale < 0.92, "calibrated from the open hand"
        outcomes = [driver.run_episode(seed) for seed in (0, 1, 5)]
    finally:
        driver.close()
    for o in outcomes:
        assert o.success and o.subtask_success, o
        assert o.completion_time is not None and o.completion_time < 8.0
        assert o.aligned_fraction > 0.95 and o.alignment_error_mean < 0.05, o
    assert len({o.steps for o in outcomes}) > 1  # different seeds, different episodes
    assert np.isfinite([o.alignment_error_mean for o in outcomes]).all()
