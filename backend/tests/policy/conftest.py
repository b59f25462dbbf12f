"""Synthetic episodes and a small trained policy shared by the policy tests (seconds on a CPU)."""

from __future__ import annotations

import pytest
import torch
from synthetic_episodes import reach_episodes

from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.training import train


@pytest.fixture(autouse=True)
def _threads():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture
def tiny() -> DiffusionConfig:
    return DiffusionConfig.preset("tiny")


@pytest.fixture(scope="session")
def trained(tmp_path_factory):
    """A tiny state-mode policy trained on 16 reach episodes with goals in [-0.5, 0.5]^2."""
    torch.set_num_threads(1)
    episodes = reach_episodes(16, goal_range=0.5)
    cfg = DiffusionConfig.preset(
        "tiny", epochs=30, checkpoint_every=30, batch_size=64, lr=3e-3, unet_dropout=0.2, encoder_dropout=0.2
    )
    result = train(cfg, episodes, tmp_path_factory.mktemp("trained"), resume=False)
    return result, episodes
