"""Model pieces: config, normaliser, conv, U-Net, DDIM, EMA, dropout switch, shapes in every observation mode."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from synthetic_episodes import reach_episodes

from vrdagger.policy.configuration_diffusion import ConfigError, DiffusionConfig, PolicyShapes
from vrdagger.policy.dataset import EpisodeDataset
from vrdagger.policy.ddim import DDIMSampler
from vrdagger.policy.ema import EMA
from vrdagger.policy.modeling_diffusion import DiffusionPolicy
from vrdagger.policy.noise_scheduler import DDPMSchedule
from vrdagger.policy.normalizer import Normalizer
from vrdagger.policy.training import build_policy
from vrdagger.policy.unet1d import ConditionalUnet1D, Conv1d


def test_presets_validate_and_round_trip():
    for name in ("cpu-small", "paper", "tiny", "cpu-small-rgb"):
        cfg = DiffusionConfig.preset(name)
        assert DiffusionConfig.from_dict(cfg.to_dict()) == cfg
    paper = DiffusionConfig.preset("paper")
    assert paper.down_dims == (256, 512, 1024) and paper.epochs == 1200 and paper.obs_mode == "rgb"
    assert paper.resnet_widths == (64, 128, 256, 512) and paper.resnet_blocks == 2
    small = DiffusionConfig.preset("cpu-small")
    assert (small.n_obs_steps, small.horizon, small.n_action_steps, small.obs_mode) == (2, 16, 8, "state")


@pytest.mark.parametrize(
    "field,value,needle",
    [
        ("obs_mode", "depth", "obs_mode"),
        ("horizon", 15, "multiple of 2"),
        ("unet_dropout", 1.0, "[0, 1)"),
        ("n_action_steps", 16, "n_action_steps"),
        ("num_inference_steps", 0, "num_inference_steps"),
        ("mc_masks", "episode", "mc_masks"),
    ],
)
def test_bad_config_is_refused_with_the_field(field, value, needle):
    with pytest.raises(ConfigError, match=None) as err:
        DiffusionConfig.preset("cpu-small", **{field: value})
    assert needle in str(err.value)


def test_incompatibilities_list_every_architecture_difference():
    a = DiffusionConfig.preset("cpu-small")
    b = a.replace(down_dims=(16, 32, 64), unet_dropout=0.3, epochs=5, lr=0.1)
    diffs = a.incompatibilities(b)
    assert len(diffs) == 2 and any("down_dims" in d for d in diffs) and any("unet_dropout" in d for d in diffs)


def test_normalizer_maps_to_unit_range_and_inverts_and_keeps_constant_dims():
    norm = Normalizer({"x": 3})
    data = np.stack([np.linspace(-2, 4, 50), np.full(50, 7.0), np.linspace(0, 1e-3, 50)], axis=1)
    norm.fit({"x": data})
    x = torch.tensor(data, dtype=torch.float32)
    n = norm.normalize("x", x)
    assert torch.allclose(n[:, 0].min(), torch.tensor(-1.0)) and torch.allclose(n[:, 0].max(), torch.tensor(1.0))
    assert torch.all(n[:, 1] == 0)
    assert torch.allclose(norm.unnormalize("x", n), x, atol=1e-5)


@pytest.mark.parametrize(
    "batch,length,c_in,c_out,k,stride",
    [
        (1, 16, 8, 16, 5, 1),
        (3, 4, 16, 16, 5, 1),
        (2, 8, 8, 4, 1, 1),
        (10, 16, 24, 40, 3, 1),
        (1, 16, 8, 8, 3, 2),
        (10, 16, 24, 24, 3, 2),
        (64, 16, 8, 8, 5, 1),
    ],
)  # 64 x 16 > unet1d.SMALL: PyTorch's own kernel
def test_fast_conv1d_equals_torch_conv1d(batch, length, c_in, c_out, k, stride):
    torch.manual_seed(0)
    conv = Conv1d(c_in, c_out, k, stride, padding=k // 2)
    x = torch.randn(batch, c_in, length)
    assert conv.bias is not None
    ref = torch.nn.functional.conv1d(x, conv.weight, conv.bias, stride, padding=k // 2)
    assert conv(x).is_contiguous() and torch.allclose(conv(x), ref, atol=1e-5)
    with torch.inference_mode():  # the cached weight layout, and that a changed weight invalidates it
        assert torch.allclose(conv(x), ref, atol=1e-5)
        conv.weight.mul_(2.0)
        conv.bias.mul_(2.0)
        assert torch.allclose(conv(x), 2 * ref, atol=1e-5)
    x.requires_grad_(True)
    conv(x).sum().backward()  # training: gradients flow through the GEMM path
    assert conv.weight.grad is not None and x.grad is not None


def test_unet_prepared_condition_equals_plain_forward():
    torch.manual_seed(0)
    net = ConditionalUnet1D(5, 12, (16, 32), 5, 4, 16, 0.0).eval()
    x, cond = torch.randn(3, 16, 5), torch.randn(3, 12)
    k = torch.full((3,), 7)
    with torch.inference_mode():
        assert torch.allclose(net.prepare(cond)(x, k), net(x, k, cond), atol=1e-5)
        linear = net.step_encoder[1]
        assert isinstance(linear, torch.nn.Linear)
        linear.weight.mul_(1.5)  # the timestep part is cached across chunks until a weight changes
        assert torch.allclose(net.prepare(cond)(x, k), net(x, k, cond), atol=1e-5)
    assert torch.allclose(net.prepare(cond)(x, k), net(x, k, cond), atol=1e-5)  # with autograd: no cache
    assert net(x, k, cond).shape == (3, 16, 5)


def test_ddpm_schedule_and_ddim_steps():
    sched = DDPMSchedule(100, "squaredcos_cap_v2")
    assert sched.alphas_cumprod[0] > 0.99 and sched.alphas_cumprod[-1] < 1e-3
    sampler = DDIMSampler(sched, 10)
    assert sampler.timesteps == [90, 80, 70, 60, 50, 40, 30, 20, 10, 0]
    # an oracle eps that knows x0 recovers it in one step from any noise level
    x0 = torch.rand(4, 16, 3) * 1.6 - 0.8
    noise = torch.randn_like(x0)
    xt = sched.add_noise(x0, noise, torch.full((4,), 90))
    abar = sched.alphas_cumprod

    def oracle(x, k):
        a = abar[k[0]].float()
        return (x - a.sqrt() * x0) / (1 - a).sqrt()

    assert torch.allclose(sampler.sample(oracle, xt), x0, atol=1e-4)


def test_ema_follows_the_decay_warmup():
    model = torch.nn.Linear(2, 1, bias=False)
    torch.nn.init.zeros_(model.weight)
    ema = EMA(model, power=0.75, max_decay=0.9999)
    assert ema.decay() == 0.0  # first update copies
    model.weight.data.fill_(1.0)
    ema.update(model)
    assert torch.all(ema.model.weight == 1.0)
    d = ema.decay()
    model.weight.data.fill_(3.0)
    ema.update(model)
    assert torch.allclose(ema.model.weight, torch.full((1, 2), d * 1.0 + (1 - d) * 3.0))
    assert 0 < d < 1


@pytest.mark.parametrize("mode", ["state", "rgb", "rgb+state"])
def test_shapes_in_every_observation_mode(mode):
    cfg = DiffusionConfig.preset("tiny", obs_mode=mode)
    ds = EpisodeDataset(reach_episodes(3, images=True), cfg)
    policy = build_policy(cfg, ds)
    batch = ds.batch(torch.arange(5))
    assert batch["action"].shape == (5, 16, 2) and batch["proprio"].shape == (5, 2, 2)
    loss = policy.compute_loss(batch, torch.Generator().manual_seed(0))
    assert loss.dim() == 0 and torch.isfinite(loss)
    policy.eval()
    obs = {k: v for k, v in batch.items() if k != "action"}
    chunk = policy.predict_action_chunk(obs)
    assert chunk.shape == (5, 16, 2)
    assert policy.select_actions(obs).shape == (5, 8, 2)
    if mode != "state":
        assert "image.front" in policy.obs_keys()


def test_sampling_is_deterministic_given_noise_and_dropout_switches():
    cfg = DiffusionConfig.preset("tiny", unet_dropout=0.3, encoder_dropout=0.3)
    ds = EpisodeDataset(reach_episodes(3), cfg)
    policy = build_policy(cfg, ds).eval()
    obs = {k: v for k, v in ds.batch(torch.arange(4)).items() if k != "action"}
    noise = policy.initial_noise(4, torch.Generator().manual_seed(1))
    a = policy.predict_action_chunk(obs, noise=noise)
    assert torch.equal(a, policy.predict_action_chunk(obs, noise=noise))  # eval: dropout off
    policy.set_mc_dropout(True)
    b = policy.predict_action_chunk(obs, noise=noise)
    policy.set_mc_dropout(False)
    assert not torch.allclose(a, b)
    with policy.mc_dropout():
        assert not torch.equal(policy.predict_action_chunk(obs, noise=noise), a)
    assert torch.equal(policy.predict_action_chunk(obs, noise=noise), a)


def test_missing_or_misshaped_observation_is_refused():
    cfg = DiffusionConfig.preset("tiny")
    policy = DiffusionPolicy(cfg, PolicyShapes(action_dim=2, proprio_dim=2, object_dim=2)).eval()
    with pytest.raises(KeyError, match="object"):
        policy.predict_action_chunk({"proprio": torch.zeros(1, 2, 2)})
    with pytest.raises(ValueError, match="expected"):
        policy.predict_action_chunk({"proprio": torch.zeros(1, 3, 2), "object": torch.zeros(1, 3, 2)})
