"""The inference fast paths (closed-form Mish, dropout masks from raw bits) compute what the standard ops do."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from vrdagger.policy import activations
from vrdagger.policy.activations import mish
from vrdagger.policy.dropout import SwitchableDropout, dropout_from_bits


@pytest.mark.parametrize("shape", [(1, 96, 16), (10, 96, 16), (10, 192, 8)])
def test_mish_matches_the_native_kernel_on_both_paths(shape):
    x = torch.randn(shape) * 6
    x.view(-1)[:6] = torch.tensor([-100.0, -30.0, -1e-8, 0.0, 19.9, 1e4])  # tails, zero, past the clamp
    expected = F.mish(x)
    with torch.inference_mode():
        got = mish(x)
    assert torch.allclose(got, expected, rtol=1e-5, atol=1e-6)
    assert (x.numel() >= activations.FAST_MIN_NUMEL) == (shape[0] == 10)  # both paths are exercised


def test_mish_keeps_the_native_kernel_under_autograd():
    x = torch.randn(10, 96, 16, requires_grad=True)
    mish(x).sum().backward()
    reference = x.detach().clone().requires_grad_(True)
    F.mish(reference).sum().backward()
    assert torch.equal(x.grad, reference.grad)


def test_dropout_from_bits_drops_at_rate_p_and_keeps_the_mean():
    torch.manual_seed(0)
    x = torch.ones(400_000)
    y = dropout_from_bits(x, 0.1)
    dropped = (y == 0).float().mean().item()
    assert abs(dropped - 0.1) < 0.003
    assert abs(y.mean().item() - 1.0) < 0.005
    zero, kept = torch.unique(y).tolist()
    assert zero == 0.0 and kept == pytest.approx(32768 / (32768 - round(0.1 * 32768)))


def test_dropout_from_bits_masks_are_independent_and_reproducible():
    torch.manual_seed(3)
    a = dropout_from_bits(torch.ones(10, 96, 16), 0.5)
    torch.manual_seed(3)
    b = dropout_from_bits(torch.ones(10, 96, 16), 0.5)
    assert torch.equal(a, b) and a.shape == (10, 96, 16)
    kept = (a > 0).float().flatten()
    # neighbouring elements come from the same 64-bit draw: their masks must still be uncorrelated
    correlation = torch.corrcoef(torch.stack([kept[:-1], kept[1:]]))[0, 1].item()
    assert abs(correlation) < 0.02


def test_switchable_dropout_uses_the_bit_masks_only_for_mc_inference():
    layer = SwitchableDropout(0.2)
    x = torch.ones(64, 64)
    layer.eval()
    assert torch.equal(layer(x), x)  # off
    layer.mc = True
    with torch.inference_mode():
        y = layer(x)
    assert 0.1 < (y == 0).float().mean().item() < 0.3
    layer.mc = False
    layer.train()
    z = layer(x.clone().requires_grad_(True))  # training: F.dropout, differentiable
    assert z.requires_grad and 0.1 < (z == 0).float().mean().item() < 0.3
