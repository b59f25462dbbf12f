"""Per-dimension min-max normalisation to [-1, 1], fitted on the training data and saved with the weights.

For each named field x in R^d (actions, proprioception, object state):

    offset = (max + min) / 2,    half_range = max((max - min) / 2, eps),    x_n = (x - offset) / half_range.

A dimension that is constant in the data (half_range below `eps`) is only centred: it maps to 0 and stays
invertible. The training targets and the MC-dropout variance live in this space (paper, eq. uncertainty), so u_t is
comparable across action dimensions of very different units (radians, metres, 6D rotation entries).
Images are not handled here: they are scaled from uint8 to [-1, 1] in the encoder.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

EPS = 1e-4


class Normalizer(nn.Module):
    """Holds (offset, half_range) buffers per field; shapes are fixed at construction so checkpoints load."""

    fitted: torch.Tensor  # a buffer: whether `fit` has run

    def __init__(self, dims: dict[str, int]) -> None:
        super().__init__()
        self.keys = tuple(k for k, d in dims.items() if d > 0)
        for key in self.keys:
            self.register_buffer(f"{key}_offset", torch.zeros(dims[key]))
            self.register_buffer(f"{key}_half_range", torch.ones(dims[key]))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    def fit(self, data: dict[str, np.ndarray]) -> None:
        """data[key]: (N, d) samples of each field (all timesteps of all episodes)."""
        missing = [k for k in self.keys if k not in data]
        if missing:
            raise ValueError(f"normalizer fit: no data for {', '.join(missing)}")
        for key in self.keys:
            x = np.asarray(data[key], dtype=np.float64).reshape(-1, getattr(self, f"{key}_offset").numel())
            lo, hi = x.min(axis=0), x.max(axis=0)
            half = (hi - lo) / 2
            getattr(self, f"{key}_offset").copy_(torch.from_numpy((hi + lo) / 2))
            getattr(self, f"{key}_half_range").copy_(torch.from_numpy(np.where(half < EPS, 1.0, half)))
        self.fitted.fill_(True)

    def normalize(self, key: str, x: torch.Tensor) -> torch.Tensor:
        return (x - getattr(self, f"{key}_offset")) / getattr(self, f"{key}_half_range")

    def unnormalize(self, key: str, x: torch.Tensor) -> torch.Tensor:
        return x * getattr(self, f"{key}_half_range") + getattr(self, f"{key}_offset")
