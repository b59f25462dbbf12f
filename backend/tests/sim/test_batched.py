import numpy as np

from vrdagger.operators.experts import make_expert
from vrdagger.sim.batched import BatchedEnv, ExpertPolicy, rollout
from vrdagger.sim.env import VRDaggerEnv


def test_batched_rollout_matches_single_env_bit_for_bit():
    seeds = [0, 1, 2, 3]
    benv = BatchedEnv("valve", num_envs=4, nthread=2)
    policy = ExpertPolicy(benv, lambda s: make_expert(benv, seed=s))
    policy.reset(seeds)
    result = rollout(benv, policy, seeds)
    assert result.success.all()
    env = VRDaggerEnv("valve")
    for i, seed in enumerate(seeds):
        obs, _ = env.reset(seed=seed)
        expert = make_expert(env, seed=seed)
        while True:
            obs, _, terminated, truncated, info = env.step(expert.act(obs))
            if terminated or truncated:
                break
        assert benv.get_state(i) == env.get_state()
        assert np.isclose(result.completion_time[i], info["completion_time"])


def test_batched_reset_is_per_seed_and_rejects_bad_input():
    benv = BatchedEnv("drawer", num_envs=3, nthread=1)
    obs = benv.reset([5, 5, 6])
    assert np.array_equal(obs["privileged"][0], obs["privileged"][1])
    assert not np.array_equal(obs["privileged"][0], obs["privileged"][2])
    import pytest

    from vrdagger.sim.action import ActionError

    with pytest.raises(ActionError, match="shape"):
        benv.step(np.zeros((2, benv.layout.dim)))
    with pytest.raises(ValueError, match="seeds"):
        benv.reset([1])
