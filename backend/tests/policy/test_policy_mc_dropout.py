"""MC-dropout scorer: one batched N x B forward, shared initial noise, zero variance without dropout, OOD > ID."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from synthetic_episodes import reach_episodes

from vrdagger.policy.checkpoint import load_policy
from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.dataset import EpisodeDataset
from vrdagger.policy.mc_dropout import MCDropoutScorer
from vrdagger.policy.training import build_policy


def _policy(**overrides):
    cfg = DiffusionConfig.preset("tiny", **overrides)
    ds = EpisodeDataset(reach_episodes(3), cfg)
    policy = build_policy(cfg, ds).eval()
    obs = {k: v for k, v in ds.batch(torch.arange(4)).items() if k != "action"}
    return policy, obs


def test_passes_share_the_initial_noise_so_no_dropout_means_zero_variance():
    policy, obs = _policy(unet_dropout=0.0, encoder_dropout=0.0)
    scorer = MCDropoutScorer(policy, n_passes=10)
    chunks = scorer.sample_passes(obs, torch.Generator().manual_seed(0))
    assert chunks.shape == (10, 4, 16, 2)
    assert torch.allclose(chunks, chunks[:1].expand_as(chunks), atol=1e-6)
    assert torch.all(scorer.score(obs) < 1e-10)
    # and the batched passes equal a single deterministic pass from that noise
    noise = policy.initial_noise(4, torch.Generator().manual_seed(0))
    single = policy.normalizer.normalize("action", policy.predict_action_chunk(obs, noise=noise))
    assert torch.allclose(chunks[3], single, atol=1e-4)


def test_sampler_noise_option_adds_the_sampler_variance():
    policy, obs = _policy(unet_dropout=0.0, encoder_dropout=0.0)
    u = MCDropoutScorer(policy, sampler_noise=True).score(obs, torch.Generator().manual_seed(0))
    assert torch.all(u > 1e-6)


def test_dropout_gives_variance_and_restores_the_mode():
    policy, obs = _policy(unet_dropout=0.3, encoder_dropout=0.3)
    scorer = MCDropoutScorer(policy, n_passes=10)
    first = scorer.score(obs, torch.Generator().manual_seed(0))
    chunk = MCDropoutScorer(policy, n_passes=10, over="chunk").score(obs, torch.Generator().manual_seed(0))
    assert torch.all(first > 0) and torch.all(chunk > 0) and first.shape == (4,)
    assert not policy.training and not any(m.mc for m in policy.modules() if hasattr(m, "mc"))
    noise = policy.initial_noise(4, torch.Generator().manual_seed(5))
    assert torch.equal(policy.predict_action_chunk(obs, noise=noise), policy.predict_action_chunk(obs, noise=noise))


def test_score_episode_gives_a_deterministic_trace_per_step():
    policy, _ = _policy(unet_dropout=0.2, encoder_dropout=0.2)
    episode = reach_episodes(1, length=30, seed=3)[0]
    calls = []
    trace = MCDropoutScorer(policy, seed=7).score_episode(episode, batch_size=8, progress=lambda i, n: calls.append(i))
    assert trace.shape == (30,) and np.all(trace > 0)
    assert calls[-1] == 30
    again = MCDropoutScorer(policy, seed=7).score_episode(episode, batch_size=8)
    np.testing.assert_array_equal(trace, again)
    with pytest.raises(KeyError, match="object"):
        MCDropoutScorer(policy).score_episode({"proprio": episode["proprio"]})


def test_uncertainty_is_higher_off_the_demonstration_distribution(trained):
    """Goals were in [-0.5, 0.5]^2 in training; move them to +-2.5 (object pose beyond the training range)."""
    result, episodes = trained
    policy = load_policy(result.final_checkpoint)
    scorer = MCDropoutScorer(policy, seed=0)
    in_dist = np.concatenate([scorer.score_episode(ep) for ep in episodes[:4]])
    shifted = []
    for i, ep in enumerate(episodes[:4]):
        ood = dict(ep)
        ood["object"] = ep["object"] + np.float32(2.0 if i % 2 == 0 else -2.0) * np.sign(ep["object"] + 1e-6)
        shifted.append(scorer.score_episode(ood))
    out_dist = np.concatenate(shifted)
    assert out_dist.mean() > 2 * in_dist.mean(), (out_dist.mean(), in_dist.mean())
