"""Recorded rollouts keep the exact state before every step: replaying the recorded actions from any recorded
state in a fresh single environment reproduces the later recorded states bit for bit (what a takeover relies on)."""

from __future__ import annotations

import numpy as np
import pytest

from vrdagger.policy.modeling_diffusion import DiffusionPolicy
from vrdagger.policy.recorded_rollouts import record_rollouts
from vrdagger.sim.env import VRDaggerEnv
from vrdagger.sim.state import SimState


@pytest.fixture(scope="module")
def valve_policy(valve_checkpoint) -> DiffusionPolicy:
    from vrdagger.policy.checkpoint import load_policy

    return load_policy(valve_checkpoint)


def test_rollouts_keep_every_state_and_replay_exactly(valve_policy):
    seeds = [11, 12, 13]  # num_envs=2: the last batch is padded and its padding is not returned
    rollouts = record_rollouts(valve_policy, "valve", seeds, num_envs=2, nthread=1, time_limit=0.6)
    assert [r.seed for r in rollouts] == seeds
    env = VRDaggerEnv("valve", time_limit=0.6)
    try:
        for r in rollouts:
            assert r.n_steps == len(r.actions) == len(r.proprio) == env.max_steps
            assert r.sim_signature == env.signature
            env.reset(seed=r.seed)
            assert np.array_equal(env.get_state().vector, r.states[0])  # the reset state is the first one
            start = r.n_steps // 3
            env.set_state(SimState(r.states[start].copy(), r.sim_signature))
            for t in range(start, r.n_steps - 1):
                env.step(r.actions[t])
                assert np.array_equal(env.get_state().vector, r.states[t + 1]), f"seed {r.seed} step {t + 1}"
            assert not r.success  # a 2-epoch policy does not turn the valve in 0.6 s
    finally:
        env.close()
