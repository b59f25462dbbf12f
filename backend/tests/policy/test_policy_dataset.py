"""Training windows and refusal of bad datasets."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from synthetic_episodes import reach_episodes

from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.dataset import DatasetError, EpisodeDataset, observation_windows, window_index


def test_one_window_per_step_edge_padded():
    idx = window_index([5, 3], horizon=4, n_obs_steps=2)
    assert idx.shape == (8, 4)
    np.testing.assert_array_equal(idx[0], [0, 0, 1, 2])  # first obs repeated
    np.testing.assert_array_equal(idx[4], [3, 4, 4, 4])  # last action repeated
    np.testing.assert_array_equal(idx[5], [5, 5, 6, 7])  # second episode, offset
    np.testing.assert_array_equal(idx[7], [6, 7, 7, 7])


def test_batches_hold_history_and_chunk():
    cfg = DiffusionConfig.preset("tiny")
    episodes = reach_episodes(2, length=20)
    ds = EpisodeDataset(episodes, cfg)
    assert len(ds) == 40 and ds.shapes.action_dim == 2 and ds.shapes.object_dim == 2
    b = ds.batch(torch.tensor([5]))
    np.testing.assert_allclose(b["proprio"][0].numpy(), episodes[0]["proprio"][4:6])
    np.testing.assert_allclose(b["action"][0].numpy(), episodes[0]["action"][4:20])
    w = observation_windows(episodes[0], ["proprio"], np.array([0, 5]), 2)
    np.testing.assert_allclose(w["proprio"][0].numpy(), episodes[0]["proprio"][[0, 0]])


def test_too_few_episodes_is_refused():
    cfg = DiffusionConfig.preset("tiny", min_episodes=5)
    with pytest.raises(DatasetError, match="3 episode.*at least 5"):
        EpisodeDataset(reach_episodes(3), cfg)


@pytest.mark.parametrize(
    "mutate,needle",
    [
        (lambda eps: eps[1].update(action=eps[1]["action"][:, :1]), "episode 1: 'action' has per-step shape (1,)"),
        (lambda eps: eps[1].update(proprio=eps[1]["proprio"][:-2]), "different lengths"),
        (lambda eps: eps[0].pop("object"), "episode 0 lacks object"),
        (lambda eps: eps[1]["action"].__setitem__((3, 0), np.nan), "NaN"),
        (lambda eps: eps[0].update(action=eps[0]["action"][:, :, None]), "expected 2 dimensions"),
    ],
)
def test_mismatched_episodes_are_refused_with_the_reason(mutate, needle):
    episodes = reach_episodes(3)
    mutate(episodes)
    with pytest.raises(DatasetError) as err:
        EpisodeDataset(episodes, DiffusionConfig.preset("tiny"))
    assert needle in str(err.value)


def test_rgb_mode_needs_images():
    with pytest.raises(DatasetError, match="needs images"):
        EpisodeDataset(reach_episodes(3), DiffusionConfig.preset("tiny", obs_mode="rgb"))
    ds = EpisodeDataset(reach_episodes(3, images=True), DiffusionConfig.preset("tiny", obs_mode="rgb"))
    assert ds.shapes.cameras == ("front",) and ds.shapes.image_size == (24, 24)
    assert ds.batch(torch.arange(2))["image.front"].dtype == torch.uint8


def test_a_train_mask_learns_only_the_marked_actions_with_the_history_before_them():
    """A correction: 3 policy steps of history, then the human segment; only human actions are learnt."""
    cfg = DiffusionConfig.preset("tiny")
    episodes = reach_episodes(cfg.min_episodes, length=12)
    mask = np.zeros(12, dtype=bool)
    mask[3:] = True
    episodes[0] = {**episodes[0], "train_mask": mask}
    ds = EpisodeDataset(episodes, cfg)
    assert len(ds) == sum(ds.lengths) - 3  # no window is current on a history step
    first = ds.batch(torch.tensor([0]))
    to = cfg.n_obs_steps
    # its observations reach back into the history; its actions start at the first human step, edge-padded
    expected_obs = torch.from_numpy(np.asarray(episodes[0]["proprio"][3 - to + 1 : 4], dtype=np.float32))
    assert torch.equal(first["proprio"][0], expected_obs)
    actions = np.asarray(episodes[0]["action"], dtype=np.float32)
    steps = np.clip(np.arange(3 - to + 1, 3 - to + 1 + cfg.horizon), 3, 11)
    assert torch.equal(first["action"][0], torch.from_numpy(actions[steps]))
    assert len(ds.normalizer_data()["action"]) == sum(ds.lengths) - 3


@pytest.mark.parametrize(
    "mask", [np.zeros(12, dtype=bool), np.r_[np.ones(6), np.zeros(6)].astype(bool), np.ones(11, dtype=bool)]
)
def test_a_bad_train_mask_is_refused(mask):
    cfg = DiffusionConfig.preset("tiny")
    episodes = reach_episodes(cfg.min_episodes, length=12)
    episodes[0] = {**episodes[0], "train_mask": mask}
    with pytest.raises(DatasetError, match="train_mask"):
        EpisodeDataset(episodes, cfg)
