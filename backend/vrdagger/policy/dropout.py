"""Dropout that can stay on at inference: the layer behind MC dropout (Gal & Ghahramani 2016).

`SwitchableDropout` drops units with probability p when the module is in training mode *or* when its `mc`
flag is set; `set_mc_dropout(model, True)` sets the flag on every such layer of a model (encoder and U-Net), so
an `eval()` model samples dropout masks without touching anything else that depends on train/eval mode.

Masks at inference are drawn either afresh at every call, as in training, or once per pass: inside
`mc_dropout(model, masks="pass")` each layer draws its mask at its first call and reuses it for every later call
of the same shape, until the block ends. One MC pass is then one thinned network, the sample of Gal & Ghahramani's
approximate posterior, for the whole DDIM trajectory of its chunk (fresh masks would mix ten networks in one
sample), and a reused mask costs one multiplication instead of a draw.

Training uses `F.dropout`. On a CPU, inference masks come from raw random bits instead: one 64-bit draw gives
four 15-bit uniforms, much cheaper than `F.dropout`'s per-element Bernoulli (docs/policy.md, "Numbers"). p is then
rounded to a multiple of 2^-15 (0.1 -> 0.100006), a difference far below what the variance estimate resolves.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch
import torch.nn.functional as F
from torch import nn

from vrdagger.policy.configuration_diffusion import MASK_MODES


class SwitchableDropout(nn.Module):
    def __init__(self, p: float) -> None:
        super().__init__()
        self.p = float(p)
        self.mc = False
        self.frozen: dict[torch.Size, torch.Tensor] | None = None  # per-pass masks, by input shape

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.p == 0.0 or not (self.training or self.mc):
            return x
        if x.requires_grad:
            return F.dropout(x, self.p, training=True)
        if self.frozen is None:
            return x * keep_mask(x, self.p)
        mask = self.frozen.get(x.shape)
        if mask is None:
            mask = self.frozen[x.shape] = keep_mask(x, self.p)
        return x * mask

    def extra_repr(self) -> str:
        return f"p={self.p}"


def keep_mask(x: torch.Tensor, p: float) -> torch.Tensor:
    """An inverted-dropout mask shaped like x: 0 with probability p, else 1 / (1 - p), from the global torch RNG."""
    if x.device.type != "cpu":
        return (torch.rand_like(x) >= p).to(x.dtype) / (1.0 - p)
    threshold = round(p * 32768)  # keep test: 15 random bits >= round(p * 2^15)
    n = x.numel()
    bits = torch.empty((n + 3) // 4, dtype=torch.int64).random_().view(torch.int16)[:n].view(x.shape)
    keep = (bits & 0x7FFF) >= threshold  # random_() leaves every fourth lane's sign bit 0: use 15 bits
    return keep.to(x.dtype).mul_(32768 / (32768 - threshold))


def dropout_layers(model: nn.Module) -> list[SwitchableDropout]:
    return [m for m in model.modules() if isinstance(m, SwitchableDropout)]


def set_mc_dropout(model: nn.Module, active: bool) -> None:
    for layer in dropout_layers(model):
        layer.mc = active


@contextmanager
def mc_dropout(model: nn.Module, active: bool = True, masks: str = "step") -> Iterator[None]:
    """with mc_dropout(policy): ... - dropout on (or off) inside the block, restored after. masks="pass" keeps each
    layer's first mask (per input shape) for the whole block; "step" draws a fresh one at every call."""
    if masks not in MASK_MODES:
        raise ValueError(f"masks must be one of {MASK_MODES}, got {masks!r}")
    layers = dropout_layers(model)
    before = [(layer.mc, layer.frozen) for layer in layers]
    for layer in layers:
        layer.mc = active
        layer.frozen = {} if masks == "pass" else None
    try:
        yield
    finally:
        for layer, (mc, frozen) in zip(layers, before, strict=True):
            layer.mc, layer.frozen = mc, frozen
