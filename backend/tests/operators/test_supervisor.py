"""The simulated supervisor: its rule on known progress signals, its noise, its reproducibility."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from vrdagger.operators.supervisor import SimulatedSupervisor, stall_onset, window_stalls

HZ = 20.0
STRETCH = 20  # 1 s at 20 Hz


def progress_stalling_at(stall: int, n_steps: int = 160, level: float = 0.6) -> np.ndarray:
    """Steady progress up to `stall`, then flat at `level` (a policy stuck halfway)."""
    ramp = np.linspace(0.0, level, stall, endpoint=False)
    return np.concatenate([ramp, np.full(n_steps - stall, level)])


def attentive(seed: int = 0, **options) -> SimulatedSupervisor:
    return SimulatedSupervisor(np.random.default_rng(seed), lapse_p=0.0, **options)


def test_stall_and_regress_count_progress_and_done_does_not():
    progress = np.concatenate([np.linspace(0, 0.5, 40), np.full(40, 0.5), np.linspace(0.5, 0.3, 40)])
    assert not window_stalls(progress, 0, 40, STRETCH)
    assert window_stalls(progress, 40, 80, STRETCH)  # flat
    assert window_stalls(progress, 80, 120, STRETCH)  # going back
    assert window_stalls(progress, 20, 60, STRETCH)  # moving at first, then a 1 s freeze inside the window
    assert not window_stalls(progress, 10, 48, STRETCH)  # stops for under a second: not yet a stall
    assert not window_stalls(np.full(40, 1.0), 0, 40, STRETCH)  # the goal holds: nothing to correct
    with pytest.raises(ValueError, match="outside the rollout"):
        window_stalls(progress, 100, 140, STRETCH)


def test_picks_the_earliest_stalled_snippet_whatever_its_rank():
    progress = progress_stalling_at(70)
    windows = [(10, 50), (120, 160), (60, 100)]  # ranked by uncertainty; the two later ones stall
    choice = attentive().choose_snippet(progress, windows, HZ)
    assert (choice.index, choice.reason) == (2, "stall")


def test_rejects_all_when_no_snippet_stalls():
    progress = np.linspace(0.0, 0.95, 160)  # steady progress, just too slow to finish
    choice = attentive().choose_snippet(progress, [(0, 40), (60, 100), (120, 160)], HZ)
    assert (choice.index, choice.reason) == (None, "no_stall")


def test_scrubs_near_the_stall_onset_with_gaussian_noise():
    progress = progress_stalling_at(90)
    onset = stall_onset(progress, STRETCH)
    assert onset is not None and 80 <= onset <= 90  # the first second over which progress stalls
    steps = np.array([attentive(seed).choose_step(progress, HZ).step for seed in range(400)])
    errors = (steps - onset) / HZ
    assert abs(errors.mean()) < 0.05 and 0.2 < errors.std() < 0.3  # sigma 0.25 s
    assert attentive(scrub_sigma_s=0.0).choose_step(progress, HZ).step == onset


def test_scrubbing_stays_inside_the_rollout_and_rejects_without_a_stall():
    progress = np.concatenate([np.full(25, 0.0), np.linspace(0.0, 0.9, 135)])  # stalls from step 0
    assert stall_onset(progress, STRETCH) == 0
    steps = [attentive(seed, scrub_sigma_s=20.0).choose_step(progress, HZ).step for seed in range(50)]
    chosen = [step for step in steps if step is not None]
    assert len(chosen) == len(steps)  # a stall was seen: every seed chooses a step
    assert min(chosen) == 0 and max(chosen) == 159  # misjudged far either way, clipped to the rollout
    assert attentive().choose_step(np.linspace(0, 0.9, 160), HZ).step is None


def test_lapses_pick_at_random_at_the_documented_rate():
    progress = progress_stalling_at(70)
    windows = [(10, 50), (120, 160), (60, 100)]
    supervisor = SimulatedSupervisor(np.random.default_rng(3), lapse_p=0.2)
    choices = [supervisor.choose_snippet(progress, windows, HZ) for _ in range(2000)]
    lapses = [c for c in choices if c.reason == "lapse"]
    assert 0.17 < len(lapses) / len(choices) < 0.23
    assert {c.index for c in lapses} == {0, 1, 2}
    assert SimulatedSupervisor(np.random.default_rng(0), lapse_p=1.0).choose_step(progress, HZ).reason == "lapse"


def test_same_seed_same_choices():
    rng = np.random.default_rng(11)
    rollouts = [np.cumsum(rng.normal(0.005, 0.01, 160)) for _ in range(30)]
    windows = [(0, 40), (50, 90), (110, 150)]

    def run(seed):
        supervisor = SimulatedSupervisor(np.random.default_rng(seed))
        return [(supervisor.choose_snippet(p, windows, HZ), supervisor.choose_step(p, HZ)) for p in rollouts]

    assert run(5) == run(5)
    assert run(5) != run(6)


def test_bad_input_is_refused():
    legacy: Any = np.random.RandomState(0)  # not a Generator, on purpose: the check under test
    with pytest.raises(TypeError, match="numpy Generator"):
        SimulatedSupervisor(legacy)
    with pytest.raises(ValueError, match="probability"):
        SimulatedSupervisor(np.random.default_rng(0), lapse_p=1.5)
    with pytest.raises(ValueError, match="no snippet"):
        attentive().choose_snippet(np.zeros(10), [], HZ)
    with pytest.raises(ValueError, match="non-finite"):
        attentive().choose_step(np.array([0.0, np.nan]), HZ)
    with pytest.raises(ValueError, match="one value per step"):
        attentive().choose_step(np.zeros((3, 2)), HZ)
    with pytest.raises(ValueError, match="control_hz"):
        attentive().choose_step(np.zeros(10), 0.0)
