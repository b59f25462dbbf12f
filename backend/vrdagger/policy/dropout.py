"""Dropout that can stay on at inference: the layer behind MC dropout (Gal & Ghahramani 2016).

`SwitchableDropout` drops units with probability p when the module is in training mode *or* when its `mc`
flag is set; `set_mc_dropout(model, True)` sets the flag on every such layer of a model (encoder and U-Net), so
an `eval()` model samples dropout masks without touching anything else that depends on train/eval mode.

Training uses `F.dropout`. MC dropout at inference (no autograd, on a CPU) draws its masks from raw random bits
instead: one 64-bit draw gives four 15-bit uniforms, ~5x cheaper than `F.dropout`'s per-element Bernoulli, which
was 7 % of an N = 10 scoring pass. p is then rounded to a multiple of 2^-15 (0.1 -> 0.100006), a difference far
below what the variance estimate resolves.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch
import torch.nn.functional as F
from torch import nn


class SwitchableDropout(nn.Module):
    def __init__(self, p: float) -> None:
        super().__init__()
        self.p = float(p)
        self.mc = False

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.p == 0.0 or not (self.training or self.mc):
            return x
        if x.requires_grad or x.device.type != "cpu":
            return F.dropout(x, self.p, training=True)
        return dropout_from_bits(x, self.p)

    def extra_repr(self) -> str:
        return f"p={self.p}"


def dropout_from_bits(x: torch.Tensor, p: float) -> torch.Tensor:
    """Inverted dropout with keep test (15 random bits) >= round(p * 2^15), drawn from the global torch RNG."""
    threshold = round(p * 32768)
    n = x.numel()
    bits = torch.empty((n + 3) // 4, dtype=torch.int64).random_().view(torch.int16)[:n].view(x.shape)
    keep = (bits & 0x7FFF) >= threshold  # random_() leaves every fourth lane's sign bit 0: use 15 bits
    return x * keep * (32768 / (32768 - threshold))


def dropout_layers(model: nn.Module) -> list[SwitchableDropout]:
    return [m for m in model.modules() if isinstance(m, SwitchableDropout)]


def set_mc_dropout(model: nn.Module, active: bool) -> None:
    for layer in dropout_layers(model):
        layer.mc = active


@contextmanager
def mc_dropout(model: nn.Module, active: bool = True) -> Iterator[None]:
    """with mc_dropout(policy): ... - dropout on (or off) inside the block, restored after."""
    layers = dropout_layers(model)
    before = [layer.mc for layer in layers]
    for layer in layers:
        layer.mc = active
    try:
        yield
    finally:
        for layer, flag in zip(layers, before, strict=True):
            layer.mc = flag
