"""A task's progress signal (what the simulated supervisor watches): 0 near the start, 1 at the goal, and it
rises over a scripted expert's successful episode."""

from __future__ import annotations

import numpy as np
import pytest

from vrdagger.operators.experts import make_expert
from vrdagger.sim.env import VRDaggerEnv
from vrdagger.sim.replay import replay_progress


@pytest.mark.parametrize("task", ["valve", "drawer", "pan"])
def test_progress_rises_to_one_over_an_experts_episode(task):
    env = VRDaggerEnv(task, time_limit=12.0)
    try:
        obs, _ = env.reset(seed=3)
        expert = make_expert(env, seed=3)
        states = [env.get_state().vector]
        while not env.success and env.step_count < env.max_steps:
            obs, *_ = env.step(expert.act(obs))
            states.append(env.get_state().vector)
        assert env.success, f"the {task} expert reaches its goal from seed 3"
    finally:
        env.close()
    progress = replay_progress(task, np.stack(states))
    assert progress.shape == (len(states),) and np.all((progress >= 0) & (progress <= 1))
    assert progress[0] < 0.2 and progress[-1] == 1.0
    first, _, last = np.array_split(progress, 3)
    assert first.mean() < last.mean() and first.max() < 1.0  # it rises on the whole
    assert first[-1] > first[0]  # a purposeful reach reads as progress, not as a stall
