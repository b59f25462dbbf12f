"""Observation encoder: a small ResNet per camera (GroupNorm, spatial softmax) and an MLP for the low-dim state.

Observations are a flat dict of tensors with a time axis of length n_obs_steps:

    "proprio"        (B, To, P)        hand joint positions + 6D end-effector pose (normalised by the policy)
    "object"         (B, To, K)        privileged object state (state and rgb+state modes)
    "image.<camera>" (B, To, H, W, 3)  uint8 RGB (rgb and rgb+state modes)

Each timestep is encoded separately and the features of the To steps are concatenated into the U-Net's global
condition. The encoder is split in two so that MC dropout stays cheap:

* `trunk(obs)` is deterministic and holds the heavy part (the ResNets up to their spatial-softmax keypoints);
* `head(features)` holds every dropout layer of the encoder (the MLPs after the keypoints and the state MLP).

The MC scorer runs the trunk once per observation and the head N times (as one batch), which samples every
dropout layer of the policy while the images go through the convolutions once.

ResNet ("basic" blocks, He et al. 2016) with BatchNorm replaced by GroupNorm, as Diffusion Policy does for
EMA-friendly training: stem Conv 7x7/2 -> GN -> ReLU, then one stage per width in `resnet_widths` (the first at
stride 1, the others at stride 2), `resnet_blocks` blocks each. Widths 64/128/256/512 with 2 blocks is ResNet-18's
trunk. Spatial softmax (Levine et al. 2016): a 1x1 convolution to K maps, a softmax over pixels per map, and the
expected (x, y) image coordinates per map, in [-1, 1]: 2K numbers per camera.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from vrdagger.policy.activations import Mish
from vrdagger.policy.configuration_diffusion import DiffusionConfig, PolicyShapes
from vrdagger.policy.dropout import SwitchableDropout


class BasicBlock(nn.Module):
    def __init__(self, c_in: int, c_out: int, stride: int, groups: int) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False)
        self.gn1 = nn.GroupNorm(groups, c_out)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, 1, 1, bias=False)
        self.gn2 = nn.GroupNorm(groups, c_out)
        self.down = (
            nn.Sequential(nn.Conv2d(c_in, c_out, 1, stride, bias=False), nn.GroupNorm(groups, c_out))
            if stride != 1 or c_in != c_out
            else nn.Identity()
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = F.relu(self.gn1(self.conv1(x)))
        return F.relu(self.gn2(self.conv2(h)) + self.down(x))


class SpatialSoftmax(nn.Module):
    def __init__(self, c_in: int, keypoints: int) -> None:
        super().__init__()
        self.proj = nn.Conv2d(c_in, keypoints, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, _, h, w = x.shape
        attn = self.proj(x).flatten(2).softmax(dim=-1)  # (B, K, HW)
        ys = torch.linspace(-1, 1, h, device=x.device, dtype=x.dtype)
        xs = torch.linspace(-1, 1, w, device=x.device, dtype=x.dtype)
        grid_y, grid_x = torch.meshgrid(ys, xs, indexing="ij")
        grid = torch.stack([grid_x.flatten(), grid_y.flatten()], dim=-1)  # (HW, 2)
        return (attn @ grid).reshape(b, -1)


class ResNetTrunk(nn.Module):
    """Image (N, 3, H, W) in [-1, 1] -> spatial-softmax keypoints (N, 2K), or pooled features when K = 0."""

    def __init__(self, widths: tuple[int, ...], blocks: int, groups: int, keypoints: int) -> None:
        super().__init__()
        layers: list[nn.Module] = [
            nn.Conv2d(3, widths[0], 7, 2, 3, bias=False),
            nn.GroupNorm(groups, widths[0]),
            nn.ReLU(),
        ]
        c_in = widths[0]
        for i, width in enumerate(widths):
            for j in range(blocks):
                layers.append(BasicBlock(c_in, width, 2 if (i > 0 and j == 0) else 1, groups))
                c_in = width
        self.body = nn.Sequential(*layers)
        self.pool = SpatialSoftmax(c_in, keypoints) if keypoints > 0 else None
        self.out_dim = 2 * keypoints if keypoints > 0 else c_in

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.body(x)
        return self.pool(h) if self.pool is not None else h.mean(dim=(2, 3))


def mlp(dims: list[int], dropout: float) -> nn.Sequential:
    layers: list[nn.Module] = []
    for d_in, d_out in zip(dims[:-1], dims[1:], strict=True):
        layers += [nn.Linear(d_in, d_out), Mish(), SwitchableDropout(dropout)]
    return nn.Sequential(*layers)


def random_shift(images: torch.Tensor, pad: int, generator: torch.Generator | None = None) -> torch.Tensor:
    """DrQ-style augmentation: replicate-pad by `pad` pixels and crop back at a random offset per image."""
    n, _, h, w = images.shape
    padded = F.pad(images, (pad, pad, pad, pad), mode="replicate")
    dx = torch.randint(0, 2 * pad + 1, (n,), generator=generator)
    dy = torch.randint(0, 2 * pad + 1, (n,), generator=generator)
    rows = (torch.arange(h)[None, :] + dy[:, None]).to(images.device)  # (N, H)
    cols = (torch.arange(w)[None, :] + dx[:, None]).to(images.device)  # (N, W)
    idx_n = torch.arange(n, device=images.device)[:, None, None]
    return padded.permute(0, 2, 3, 1)[idx_n, rows[:, :, None], cols[:, None, :]].permute(0, 3, 1, 2)


class ObservationEncoder(nn.Module):
    def __init__(self, config: DiffusionConfig, shapes: PolicyShapes) -> None:
        super().__init__()
        self.config, self.shapes = config, shapes
        self.cameras = shapes.cameras if config.uses_images else ()
        trunks = {
            cam: ResNetTrunk(config.resnet_widths, config.resnet_blocks, config.resnet_groups, config.spatial_keypoints)
            for cam in self.cameras
        }
        self.trunks = nn.ModuleDict(trunks)
        self.image_heads = nn.ModuleDict(
            {cam: mlp([trunks[cam].out_dim, config.image_feature_dim], config.encoder_dropout) for cam in self.cameras}
        )
        state_dim = shapes.proprio_dim + (shapes.object_dim if config.uses_object_state else 0)
        self.state_head = mlp([state_dim, *config.state_mlp_dims], config.encoder_dropout)
        self.step_dim = config.state_mlp_dims[-1] + len(self.cameras) * config.image_feature_dim
        self.out_dim = self.step_dim * config.n_obs_steps

    def trunk(
        self, obs: dict[str, torch.Tensor], augment: bool = False, generator: torch.Generator | None = None
    ) -> dict[str, torch.Tensor]:
        """Deterministic features per timestep: {'state': (B, To, S), 'image.<cam>': (B, To, 2K)}.

        `obs['proprio']` and `obs['object']` must already be normalised."""
        parts = [obs["proprio"]]
        if self.config.uses_object_state and self.shapes.object_dim:
            parts.append(obs["object"])
        out = {"state": torch.cat(parts, dim=-1)}
        for cam in self.cameras:
            images = obs[f"image.{cam}"]
            b, to = images.shape[:2]
            x = images.reshape(b * to, *images.shape[2:]).permute(0, 3, 1, 2).float() / 127.5 - 1.0
            if augment and self.config.image_shift > 0:
                x = random_shift(x, self.config.image_shift, generator)
            out[f"image.{cam}"] = self.trunks[cam](x).reshape(b, to, -1)
        return out

    def head(self, features: dict[str, torch.Tensor]) -> torch.Tensor:
        """Features from `trunk` (any batch size) -> global condition (B, To * step_dim); holds the dropout."""
        parts = [self.state_head(features["state"])]
        parts += [self.image_heads[cam](features[f"image.{cam}"]) for cam in self.cameras]
        h = torch.cat(parts, dim=-1)
        return h.flatten(1)

    def forward(
        self, obs: dict[str, torch.Tensor], augment: bool = False, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        return self.head(self.trunk(obs, augment, generator))
