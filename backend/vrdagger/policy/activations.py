"""Mish (Misra 2019), x * tanh(softplus(x)), with a faster inference path for large tensors.

PyTorch's CPU mish kernel evaluates tanh and log1p per element (~13 ns each on our 2 GHz EPYC cores). The same
function in closed form, x * n / (n + 2) with n = e^x (e^x + 2), runs as a few vectorised passes and is ~2.5x faster
on a batch of MC-dropout passes; below ~3000 elements (a single pass) its extra kernel launches cost more than they
save, and with autograd on (training) the native kernel and its fused backward stay.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

FAST_MIN_NUMEL = 3000


def mish(x: torch.Tensor) -> torch.Tensor:
    if x.requires_grad or x.numel() < FAST_MIN_NUMEL or x.device.type != "cpu":
        return F.mish(x)
    n = x.clamp(max=20.0).exp_()  # above 20, tanh(softplus(x)) is 1 in float32 and n would overflow
    n.mul_(n + 2.0)
    return n.div_(n + 2.0).mul_(x)


class Mish(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return mish(x)
