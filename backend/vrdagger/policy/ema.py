"""Exponential moving average of the weights, with Diffusion Policy's warm-up of the decay.

After `step` optimiser steps the decay is

    decay = clip(1 - (1 + step) ** -power, 0, max_decay),

so early averages follow the weights quickly and later ones are long (power 0.75: ~0.999 after 10k steps). The
averaged copy is the one used for inference and saved as the checkpoint's `ema` weights. Buffers (normaliser
statistics) are copied, not averaged.
"""

from __future__ import annotations

import copy
from typing import Generic, TypeVar

import torch
from torch import nn

ModelT = TypeVar("ModelT", bound=nn.Module)


class EMA(Generic[ModelT]):
    def __init__(self, model: ModelT, power: float = 0.75, max_decay: float = 0.9999) -> None:
        self.model = copy.deepcopy(model).eval()
        self.model.requires_grad_(False)
        self.power, self.max_decay = power, max_decay
        self.step = 0

    def decay(self) -> float:
        return min(max(1 - (1 + self.step) ** -self.power, 0.0), self.max_decay)

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        d = self.decay()
        ema_params = dict(self.model.named_parameters())
        for name, param in model.named_parameters():
            ema_params[name].mul_(d).add_(param.detach(), alpha=1 - d)
        ema_buffers = dict(self.model.named_buffers())
        for name, buf in model.named_buffers():
            ema_buffers[name].copy_(buf)
        self.step += 1

    def state_dict(self) -> dict:
        return {"model": self.model.state_dict(), "step": self.step}

    def load_state_dict(self, state: dict) -> None:
        self.model.load_state_dict(state["model"])
        self.step = int(state["step"])
