"""A trained policy as the live session's closed-loop driver (intervention mode).

The live actor asks for one action per control step; a diffusion policy answers in chunks. `LivePolicy` keeps
the last `n_obs_steps` observations, queries a chunk of `horizon` actions when its queue is empty and plays
`n_action_steps` of them, exactly as batched evaluation does, so a policy behaves the same live and offline.
It runs at the control rate it was trained at (the demonstrations' rate, `control_hz`).
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np
import torch

from vrdagger.policy.checkpoint import load_checkpoint, policy_from_checkpoint
from vrdagger.policy.sim_adapter import policy_fields, sanitize_actions

TRAINED_CONTROL_HZ = 20.0  # the simulation's default control rate, at which scripted demonstrations are collected


class LivePolicy:
    def __init__(self, checkpoint: str | Path, seed: int = 0, num_steps: int | None = None):
        payload = load_checkpoint(checkpoint)
        self.policy = policy_from_checkpoint(payload, where=str(checkpoint))
        self.policy.eval()
        self.config = self.policy.config
        self.control_hz = float(payload.get("meta", {}).get("control_hz", TRAINED_CONTROL_HZ))
        self.num_steps = num_steps
        self.generator = torch.Generator().manual_seed(seed)
        self._history: deque[dict[str, np.ndarray]] = deque(maxlen=self.config.n_obs_steps)
        self._queue: deque[np.ndarray] = deque()
        self.calls = 0

    def reset(self) -> None:
        """A new episode: forget the observation history and the actions still queued."""
        self._history.clear()
        self._queue.clear()

    def __call__(self, obs: dict) -> np.ndarray:
        fields = policy_fields(obs)
        if not self._history:  # edge-pad at the start of an episode
            self._history.extend([fields] * self.config.n_obs_steps)
        else:
            self._history.append(fields)
        if not self._queue:
            batch = {
                key: torch.from_numpy(np.stack([h[key] for h in self._history])[None]) for key in self.policy.obs_keys()
            }
            with torch.inference_mode():
                chunk = self.policy.select_actions(batch, num_steps=self.num_steps, generator=self.generator)
            self._queue.extend(chunk[0].double().numpy())
            self.calls += 1
        n_joints = len(obs["hand_qpos"])
        return sanitize_actions(self._queue.popleft(), n_joints)
