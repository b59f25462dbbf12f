"""Mish (Misra 2019), x * tanh(softplus(x)), with a faster inference path for large tensors.

PyTorch's CPU mish kernel evaluates tanh and log1p per element, while its sigmoid kernel is vectorised and much
cheaper per element. With u = sigmoid(-x), tanh(softplus(x)) = (1 - u^2) / (1 + u^2), so

    mish(x) = 2x / (1 + u^2) - x

five vectorised passes, faster than the native kernel on a batch of MC-dropout passes (absolute error at the level
of float32 rounding of x). Below FAST_MIN_NUMEL elements (a single pass) the extra kernel launches cost more than
they save, and with autograd on (training) the native kernel and its fused backward stay. The measured speed-ups:
docs/policy.md, "Numbers".
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

FAST_MIN_NUMEL = 3000


def mish(x: torch.Tensor) -> torch.Tensor:
    if x.requires_grad or x.numel() < FAST_MIN_NUMEL or x.device.type != "cpu":
        return F.mish(x)
    minus_x = x.neg()
    denominator = torch.sigmoid(minus_x).square_().add_(1.0)
    return torch.addcdiv(minus_x, x, denominator, value=2.0)


class Mish(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return mish(x)
