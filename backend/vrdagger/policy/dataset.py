"""Training windows (observation history, action chunk) cut from episodes, all in memory, gathered by index.

An episode is a mapping of per-step arrays of one length T:

    "action"         (T, A)          float, the action applied at each step (required for training)
    "proprio"        (T, P)          float
    "object"         (T, K)          float   (state, rgb+state modes)
    "image.<camera>" (T, H, W, 3)    uint8   (rgb, rgb+state modes)

There is one window per step t of each episode (the window's "current" step): it covers steps
s .. s + H - 1 with s = t - To + 1, indices clamped into [0, T - 1], so the first observation and the last action
repeat at the edges (Diffusion Policy pads the same way, but also drops the last H - Ta - To + 1 steps as current
steps; we keep them, so the policy also learns what to do at the end of a demonstration). A window's observations
are its first To steps, its action chunk all H.

An episode may also carry "train_mask" (T,) bool: only the steps it marks are current steps of training windows,
and their action chunks are edge-clamped into the marked stretch. A correction is stored that way: the policy's
steps before the takeover give the observation history, and only the human segment's actions are learnt.

`EpisodeDataset` validates the episodes (refusing with the reason), concatenates every field into one tensor and
stores the (windows x H) index table, so a batch is one `index_select` per field: no DataLoader, no per-sample
Python.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import torch

from vrdagger.policy.configuration_diffusion import DiffusionConfig, PolicyShapes

Episode = Mapping[str, np.ndarray]


class DatasetError(ValueError):
    """Episodes that cannot train this policy; the message says which episode and field, and why."""


def required_keys(config: DiffusionConfig, cameras: Sequence[str], with_action: bool = True) -> list[str]:
    keys = ["action"] if with_action else []
    keys.append("proprio")
    if config.uses_object_state:
        keys.append("object")
    if config.uses_images:
        keys += [f"image.{c}" for c in cameras]
    return keys


def episode_cameras(episode: Episode) -> tuple[str, ...]:
    return tuple(sorted(k.removeprefix("image.") for k in episode if k.startswith("image.")))


def validate_episodes(episodes: Sequence[Episode], config: DiffusionConfig) -> PolicyShapes:
    """Check the episodes against the config and each other; return the shapes they define."""
    if len(episodes) < config.min_episodes:
        raise DatasetError(f"dataset has {len(episodes)} episode(s); at least {config.min_episodes} are needed")
    cameras = episode_cameras(episodes[0]) if config.uses_images else ()
    if config.uses_images and not cameras:
        raise DatasetError(f"obs_mode {config.obs_mode!r} needs images, episode 0 has no 'image.<camera>' field")
    keys = required_keys(config, cameras)
    reference: dict[str, tuple[int, ...]] = {}
    for i, ep in enumerate(episodes):
        missing = [k for k in keys if k not in ep]
        if missing:
            raise DatasetError(f"episode {i} lacks {', '.join(missing)} (obs_mode {config.obs_mode!r})")
        lengths = {k: len(ep[k]) for k in keys}
        if len(set(lengths.values())) != 1:
            raise DatasetError(f"episode {i}: fields have different lengths {lengths}")
        if lengths["action"] < 1:
            raise DatasetError(f"episode {i} is empty")
        for key in keys:
            arr = np.asarray(ep[key])
            expected_ndim = 4 if key.startswith("image.") else 2
            if arr.ndim != expected_ndim:
                raise DatasetError(f"episode {i}: {key!r} has shape {arr.shape}, expected {expected_ndim} dimensions")
            if key.startswith("image."):
                if arr.dtype != np.uint8 or arr.shape[-1] != 3:
                    raise DatasetError(f"episode {i}: {key!r} must be uint8 (T, H, W, 3), got {arr.dtype} {arr.shape}")
            elif not np.all(np.isfinite(arr)):
                raise DatasetError(f"episode {i}: {key!r} contains NaN or inf")
            shape = arr.shape[1:]
            if key not in reference:
                reference[key] = shape
            elif shape != reference[key]:
                raise DatasetError(f"episode {i}: {key!r} has per-step shape {shape}, episode 0 has {reference[key]}")
    image_size = (0, 0)
    if cameras:
        height, width = reference[f"image.{cameras[0]}"][:2]
        image_size = (height, width)
        for cam in cameras:
            if reference[f"image.{cam}"][:2] != image_size:
                raise DatasetError(
                    f"camera {cam!r} has image size {reference[f'image.{cam}'][:2]}, "
                    f"camera {cameras[0]!r} has {image_size}"
                )
    return PolicyShapes(
        action_dim=reference["action"][0],
        proprio_dim=reference["proprio"][0],
        object_dim=reference["object"][0] if "object" in reference else 0,
        cameras=cameras,
        image_size=image_size,
    )


def window_index(
    lengths: Sequence[int], horizon: int, n_obs_steps: int, first: Sequence[int] | None = None
) -> np.ndarray:
    """(windows, horizon) int64 indices into the concatenated episodes, edge-clamped per episode into
    [first[i], length - 1] (first: 0 by default).

    One window per step t of each episode: it starts at s = t - To + 1."""
    rows, offset = [], 0
    for i, length in enumerate(lengths):
        starts = np.arange(length) - (n_obs_steps - 1)
        low = 0 if first is None else first[i]
        rows.append(np.clip(starts[:, None] + np.arange(horizon)[None, :], low, length - 1) + offset)
        offset += length
    return np.concatenate(rows).astype(np.int64)


def train_masks(episodes: Sequence[Episode]) -> list[np.ndarray]:
    """Each episode's "train_mask" (all steps when absent), checked: (T,) bool, one marked step at least, and
    the marked steps one stretch to the end (a history prefix, then what is learnt)."""
    masks = []
    for i, ep in enumerate(episodes):
        length = len(ep["action"])
        mask = np.asarray(ep.get("train_mask", np.ones(length, dtype=bool)))
        if mask.shape != (length,) or mask.dtype != bool:
            raise DatasetError(f"episode {i}: train_mask must be (T,) bool, got {mask.dtype} {mask.shape}")
        marked = np.flatnonzero(mask)
        if not len(marked) or not mask[marked[0] :].all():
            raise DatasetError(f"episode {i}: train_mask must mark one stretch of steps that runs to the end")
        masks.append(mask)
    return masks


def observation_windows(
    episode: Episode, keys: Sequence[str], steps: np.ndarray, n_obs_steps: int
) -> dict[str, torch.Tensor]:
    """Histories for the given current steps: each key -> (len(steps), To, ...), edge-padded at the start."""
    idx = np.clip(np.asarray(steps)[:, None] + np.arange(-(n_obs_steps - 1), 1)[None, :], 0, None)
    return {k: torch.from_numpy(np.ascontiguousarray(np.asarray(episode[k])[idx])) for k in keys}


class EpisodeDataset:
    def __init__(self, episodes: Sequence[Episode], config: DiffusionConfig) -> None:
        self.config = config
        self.shapes = validate_episodes(episodes, config)
        self.keys = required_keys(config, self.shapes.cameras)
        self.lengths = [len(ep["action"]) for ep in episodes]
        self.n_episodes = len(episodes)
        self.fields: dict[str, torch.Tensor] = {}
        for key in self.keys:
            arr = np.concatenate([np.asarray(ep[key]) for ep in episodes])
            self.fields[key] = torch.from_numpy(arr if key.startswith("image.") else arr.astype(np.float32))
        masks = train_masks(episodes)
        self._learnt = np.concatenate(masks)  # the steps whose actions are learnt
        windows = np.flatnonzero(self._learnt)
        first = [int(np.argmax(m)) for m in masks]
        to, horizon = config.n_obs_steps, config.horizon
        self.index = torch.from_numpy(window_index(self.lengths, horizon, to)[windows])
        self.action_index = torch.from_numpy(window_index(self.lengths, horizon, to, first)[windows])

    def __len__(self) -> int:
        return int(self.index.shape[0])

    @property
    def n_steps(self) -> int:
        return sum(self.lengths)

    def normalizer_data(self) -> dict[str, np.ndarray]:
        out = {k: v.numpy() for k, v in self.fields.items() if not k.startswith("image.")}
        out["action"] = out["action"][self._learnt]
        return out

    def batch(self, window_ids: torch.Tensor) -> dict[str, torch.Tensor]:
        """Windows -> {'action': (B, H, A), obs keys: (B, To, ...)}."""
        idx = self.index[window_ids]  # (B, H)
        to = self.config.n_obs_steps
        out = {}
        for key, tensor in self.fields.items():
            sel = self.action_index[window_ids] if key == "action" else idx[:, :to]
            out[key] = tensor[sel.reshape(-1)].reshape(*sel.shape, *tensor.shape[1:])
        return out
