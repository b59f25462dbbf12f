"""Configuration of the diffusion policy: one dataclass, presets, and a compatibility check.

The fields fall in three groups, and `DiffusionConfig.incompatibilities` only compares the first two:

* architecture (`ARCHITECTURE_FIELDS`): what the weights' shapes and meaning depend on (observation mode,
  horizon, widths, dropout placement, the diffusion schedule). A checkpoint loads only into a config that agrees on
  all of them;
* data shapes (`PolicyShapes`): action, proprioception and object-state sizes, camera names and image size,
  filled in from the dataset when training starts;
* training and inference knobs (epochs, learning rate, DDIM steps, MC passes ...): free to change between runs.

Presets (`DiffusionConfig.preset(name)`):

* ``cpu-small``: state mode, U-Net widths 64/128 (kernel 3), a 2-layer MLP encoder, 300 epochs; sized to train in
  minutes on 2 CPU cores and to sample a chunk (10 DDIM steps) within the chunk-time target on one core. The
  U-Net's narrowest representation (widest width x horizon / 2^(levels-1)) must stay well above action_dim x
  horizon (21 x 16 for the XHand), or the network cannot even pass the noise through: widths 32/64/128 (128 x 4
  numbers) plateaued on Valve. 64/128 rather than 96/192 for the FLOPs, which MC-dropout scoring pays ten times
  over: trained for 200 epochs it falls short of 96/192, for 300 epochs it matches or beats it. The figures are in
  docs/policy.md, "Numbers";
* ``paper``: rgb mode, a ResNet-18-size encoder per camera (widths 64/128/256/512, two basic blocks per stage,
  GroupNorm, spatial softmax), U-Net widths 256/512/1024, 1200 epochs; for a GPU;
* ``tiny``: for tests, seconds on a CPU.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

MASK_MODES = ("pass", "step")  # MC-dropout masks at inference: one per pass, or fresh each call (policy.dropout)
OBS_MODES = ("state", "rgb", "rgb+state")
MC_OVER = ("first", "chunk")


class ConfigError(ValueError):
    """A configuration that cannot be used; the message says which field and why."""


@dataclass(frozen=True)
class PolicyShapes:
    """Sizes taken from the data. `cameras` and `image_size` are empty / 0 in state mode."""

    action_dim: int
    proprio_dim: int
    object_dim: int = 0
    cameras: tuple[str, ...] = ()
    image_size: tuple[int, int] = (0, 0)  # (height, width)

    def to_dict(self) -> dict[str, Any]:
        return {
            "action_dim": self.action_dim,
            "proprio_dim": self.proprio_dim,
            "object_dim": self.object_dim,
            "cameras": list(self.cameras),
            "image_size": list(self.image_size),
        }

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> PolicyShapes:
        return cls(
            int(raw["action_dim"]),
            int(raw["proprio_dim"]),
            int(raw.get("object_dim", 0)),
            tuple(raw.get("cameras", ())),
            tuple(raw.get("image_size", (0, 0))),
        )  # type: ignore[arg-type]


@dataclass
class DiffusionConfig:
    # ---- observations ----------------------------------------------------------------------------------------
    obs_mode: str = "state"  # state | rgb | rgb+state
    n_obs_steps: int = 2
    horizon: int = 16
    n_action_steps: int = 8
    # ---- encoder ---------------------------------------------------------------------------------------------
    state_mlp_dims: tuple[int, ...] = (256, 256)  # proprioception (+ object state in state modes) MLP
    resnet_widths: tuple[int, ...] = (32, 64, 128)  # one stage per width
    resnet_blocks: int = 1  # basic blocks per stage
    resnet_groups: int = 8  # GroupNorm groups
    spatial_keypoints: int = 32  # spatial softmax keypoints per camera (0: global average pooling)
    image_feature_dim: int = 64
    encoder_dropout: float = 0.1  # in the encoder's feature heads
    # ---- U-Net -----------------------------------------------------------------------------------------------
    down_dims: tuple[int, ...] = (64, 128)
    kernel_size: int = 3
    n_groups: int = 8
    diffusion_step_embed_dim: int = 64
    unet_dropout: float = 0.1  # inside every residual block
    # ---- diffusion -------------------------------------------------------------------------------------------
    num_train_timesteps: int = 100
    beta_schedule: str = "squaredcos_cap_v2"
    beta_start: float = 1e-4
    beta_end: float = 2e-2
    clip_sample: bool = True
    clip_sample_range: float = 1.0
    # ---- inference (free to change) --------------------------------------------------------------------------
    num_inference_steps: int = 10  # DDIM steps
    ddim_eta: float = 0.0
    mc_passes: int = 10
    mc_over: str = "first"  # first | chunk: u_t over the first predicted action or the whole chunk
    mc_sampler_noise: bool = False  # True: a fresh initial noise per pass (variance then includes the sampler)
    mc_masks: str = "pass"  # pass: one dropout mask per pass for its whole DDIM trajectory | step: fresh per step
    # ---- training (free to change) ---------------------------------------------------------------------------
    epochs: int = 300
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-6
    warmup_steps: int = 200
    grad_clip: float = 1.0
    ema_power: float = 0.75
    ema_max_decay: float = 0.9999
    checkpoint_every: int = 25  # epochs
    seed: int = 0
    min_episodes: int = 2
    image_shift: int = 4  # random-shift augmentation in pixels for rgb modes (0: off)
    preset_name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        for name in ("state_mlp_dims", "resnet_widths", "down_dims"):
            setattr(self, name, tuple(int(v) for v in getattr(self, name)))
        self.validate()

    # ---- checks ----------------------------------------------------------------------------------------------
    def validate(self) -> None:
        def bad(name: str, why: str) -> None:
            raise ConfigError(f"config field {name}={getattr(self, name)!r}: {why}")

        if self.obs_mode not in OBS_MODES:
            bad("obs_mode", f"must be one of {OBS_MODES}")
        if self.mc_over not in MC_OVER:
            bad("mc_over", f"must be one of {MC_OVER}")
        if self.mc_masks not in MASK_MODES:
            bad("mc_masks", f"must be one of {MASK_MODES}")
        if self.n_obs_steps < 1:
            bad("n_obs_steps", "must be >= 1")
        factor = 2 ** (len(self.down_dims) - 1)
        if self.horizon % factor:
            bad("horizon", f"must be a multiple of {factor} (the U-Net halves it {len(self.down_dims) - 1} times)")
        if not 1 <= self.n_action_steps <= self.horizon - self.n_obs_steps + 1:
            bad("n_action_steps", f"must be in [1, horizon - n_obs_steps + 1 = {self.horizon - self.n_obs_steps + 1}]")
        for name in ("unet_dropout", "encoder_dropout"):
            if not 0.0 <= getattr(self, name) < 1.0:
                bad(name, "must be in [0, 1)")
        if any(d % self.n_groups for d in self.down_dims):
            bad("down_dims", f"every width must be divisible by n_groups={self.n_groups}")
        if any(w % self.resnet_groups for w in self.resnet_widths):
            bad("resnet_widths", f"every width must be divisible by resnet_groups={self.resnet_groups}")
        if not 1 <= self.num_inference_steps <= self.num_train_timesteps:
            bad("num_inference_steps", f"must be in [1, num_train_timesteps={self.num_train_timesteps}]")
        if self.beta_schedule not in ("squaredcos_cap_v2", "linear"):
            bad("beta_schedule", "must be squaredcos_cap_v2 or linear")
        for name in ("mc_passes", "epochs", "batch_size", "checkpoint_every", "min_episodes"):
            if getattr(self, name) < 1:
                bad(name, "must be >= 1")

    @property
    def uses_images(self) -> bool:
        return self.obs_mode in ("rgb", "rgb+state")

    @property
    def uses_object_state(self) -> bool:
        return self.obs_mode in ("state", "rgb+state")

    # ---- serialisation ---------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
        return out

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> DiffusionConfig:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(raw) - known)
        if unknown:
            raise ConfigError(f"unknown config fields: {', '.join(unknown)}")
        return cls(**raw)

    def replace(self, **changes: Any) -> DiffusionConfig:
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ConfigError(f"unknown config fields: {', '.join(unknown)}")
        return dataclasses.replace(self, **changes)

    def incompatibilities(self, other: DiffusionConfig) -> list[str]:
        """Architecture fields on which the two configs differ, as 'field: self != other' lines."""
        a, b = self.to_dict(), other.to_dict()
        return [f"{name}: {a[name]!r} != {b[name]!r}" for name in ARCHITECTURE_FIELDS if a[name] != b[name]]

    # ---- presets ---------------------------------------------------------------------------------------------
    @classmethod
    def preset(cls, name: str, **overrides: Any) -> DiffusionConfig:
        try:
            base = PRESETS[name]
        except KeyError:
            raise ConfigError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}") from None
        return cls(**{**base, **overrides, "preset_name": name})


ARCHITECTURE_FIELDS: tuple[str, ...] = (
    "obs_mode",
    "n_obs_steps",
    "horizon",
    "state_mlp_dims",
    "resnet_widths",
    "resnet_blocks",
    "resnet_groups",
    "spatial_keypoints",
    "image_feature_dim",
    "encoder_dropout",
    "down_dims",
    "kernel_size",
    "n_groups",
    "diffusion_step_embed_dim",
    "unet_dropout",
    "num_train_timesteps",
    "beta_schedule",
    "beta_start",
    "beta_end",
    "clip_sample",
    "clip_sample_range",
)

PRESETS: dict[str, dict[str, Any]] = {
    "cpu-small": {},  # the dataclass defaults
    "cpu-small-rgb": {"obs_mode": "rgb", "batch_size": 64},
    "paper": {
        "obs_mode": "rgb",
        "resnet_widths": (64, 128, 256, 512),
        "resnet_blocks": 2,
        "resnet_groups": 16,
        "spatial_keypoints": 32,
        "image_feature_dim": 256,
        "down_dims": (256, 512, 1024),
        "kernel_size": 5,
        "n_groups": 8,
        "diffusion_step_embed_dim": 128,
        "state_mlp_dims": (256, 256),
        "epochs": 1200,
        "batch_size": 64,
        "lr": 1e-4,
        "weight_decay": 1e-6,
        "warmup_steps": 500,
        "checkpoint_every": 50,
        "num_inference_steps": 16,
    },
    "tiny": {
        "state_mlp_dims": (32,),
        "resnet_widths": (8, 16),
        "resnet_groups": 4,
        "spatial_keypoints": 4,
        "image_feature_dim": 16,
        "down_dims": (16, 32),
        "n_groups": 4,
        "diffusion_step_embed_dim": 16,
        "num_train_timesteps": 20,
        "num_inference_steps": 4,
        "epochs": 4,
        "batch_size": 32,
        "checkpoint_every": 2,
        "warmup_steps": 5,
        "min_episodes": 2,
    },
}
