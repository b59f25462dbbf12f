"""The inference fast paths (closed-form Mish, dropout masks from raw bits, convolutions as one GEMM) compute what
the standard ops do."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from vrdagger.policy import activations
from vrdagger.policy.activations import mish
from vrdagger.policy.dropout import SwitchableDropout, keep_mask, mc_dropout
from vrdagger.policy.unet1d import Upsample1d


@pytest.mark.parametrize("shape", [(1, 96, 16), (10, 96, 16), (10, 192, 8)])
def test_mish_matches_the_native_kernel_on_both_paths(shape):
    x = torch.randn(shape) * 6
    x.view(-1)[:6] = torch.tensor([-100.0, -30.0, -1e-8, 0.0, 19.9, 1e4])  # tails, zero, past the clamp
    expected = F.mish(x)
    with torch.inference_mode():
        got = mish(x)
    assert torch.allclose(got, expected, rtol=1e-5, atol=1e-5)  # absolute error ~ float32 eps x |x|
    assert (x.numel() >= activations.FAST_MIN_NUMEL) == (shape[0] == 10)  # both paths are exercised


def test_mish_keeps_the_native_kernel_under_autograd():
    x = torch.randn(10, 96, 16, requires_grad=True)
    mish(x).sum().backward()
    reference = x.detach().clone().requires_grad_(True)
    F.mish(reference).sum().backward()
    assert x.grad is not None and reference.grad is not None
    assert torch.equal(x.grad, reference.grad)


def test_bit_masks_drop_at_rate_p_and_keep_the_mean():
    torch.manual_seed(0)
    mask = keep_mask(torch.empty(400_000), 0.1)
    dropped = (mask == 0).float().mean().item()
    assert abs(dropped - 0.1) < 0.003
    assert abs(mask.mean().item() - 1.0) < 0.005
    zero, kept = torch.unique(mask).tolist()
    assert zero == 0.0 and kept == pytest.approx(32768 / (32768 - round(0.1 * 32768)))


def test_bit_masks_are_independent_and_reproducible():
    torch.manual_seed(3)
    a = keep_mask(torch.empty(10, 96, 16), 0.5)
    torch.manual_seed(3)
    b = keep_mask(torch.empty(10, 96, 16), 0.5)
    assert torch.equal(a, b) and a.shape == (10, 96, 16)
    kept = (a > 0).float().flatten()
    # neighbouring elements come from the same 64-bit draw: their masks must still be uncorrelated
    correlation = torch.corrcoef(torch.stack([kept[:-1], kept[1:]]))[0, 1].item()
    assert abs(correlation) < 0.02


def test_pass_masks_hold_for_the_block_and_step_masks_do_not():
    model = torch.nn.Sequential(SwitchableDropout(0.3)).eval()
    x = torch.ones(10, 32, 16)
    with torch.inference_mode():
        with mc_dropout(model, masks="pass"):
            first, again = model(x), model(x)
            other_shape = model(torch.ones(10, 32, 8))
        with mc_dropout(model, masks="pass"):
            next_block = model(x)
        with mc_dropout(model, masks="step"):
            step_a, step_b = model(x), model(x)
    assert torch.equal(first, again) and other_shape.shape == (10, 32, 8)
    assert not torch.equal(first, next_block)  # a new block (a new MC sample) draws new masks
    assert not torch.equal(step_a, step_b)
    assert 0.25 < (first == 0).float().mean().item() < 0.35
    assert torch.equal(model(x), x) and model[0].frozen is None and not model[0].mc  # restored
    with pytest.raises(ValueError, match="masks"):
        with mc_dropout(model, masks="episode"):
            pass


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


@pytest.mark.parametrize("batch", [1, 10, 64])
def test_polyphase_upsampling_matches_the_transposed_convolution(batch):
    torch.manual_seed(1)
    up = Upsample1d(32)
    x = torch.randn(batch, 32, 8)
    expected = F.conv_transpose1d(x, up.weight, up.bias, 2, 1)
    with torch.inference_mode():
        got = up(x)
    assert got.shape == (batch, 32, 16) and torch.allclose(got, expected, atol=1e-5)
    with torch.no_grad():  # a changed weight is picked up (the GEMM layout is cached per weight version)
        up.weight.mul_(-1.0)
        assert torch.allclose(up(x), F.conv_transpose1d(x, up.weight, up.bias, 2, 1), atol=1e-5)
