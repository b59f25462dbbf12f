"""DDIM sampling (Song et al. 2021) with a configurable number of steps, for an epsilon-predicting network.

Inference uses S of the T training timesteps, t_k = k * (T // S) for k = S-1 .. 0 ("leading" spacing, as
diffusers' DDIMScheduler). One step from t to t' = t - T // S, with abar_{t'} = 1 at the last step:

    x0_hat = (x_t - sqrt(1 - abar_t) eps_hat) / sqrt(abar_t)          (clipped to [-c, c] if clip_sample)
    sigma  = eta sqrt((1 - abar_t') / (1 - abar_t)) sqrt(1 - abar_t / abar_t')
    x_t'   = sqrt(abar_t') x0_hat + sqrt(1 - abar_t' - sigma^2) eps_hat + sigma z.

With eta = 0 the sampler is deterministic given the initial noise x_T: the MC-dropout scorer relies on this to
make its variance measure the dropout masks alone. The coefficients are precomputed as Python floats, so a step
is three fused tensor operations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

from vrdagger.policy.noise_scheduler import DDPMSchedule


@dataclass(frozen=True)
class _Step:
    t: int
    sqrt_abar: float
    sqrt_one_minus_abar: float
    sqrt_abar_prev: float
    dir_coef: float
    sigma: float


class DDIMSampler:
    def __init__(
        self,
        schedule: DDPMSchedule,
        num_steps: int,
        eta: float = 0.0,
        clip_sample: bool = True,
        clip_range: float = 1.0,
    ) -> None:
        if not 1 <= num_steps <= schedule.num_timesteps:
            raise ValueError(f"DDIM steps must be in [1, {schedule.num_timesteps}], got {num_steps}")
        self.num_steps, self.eta, self.clip_sample, self.clip_range = num_steps, eta, clip_sample, clip_range
        ratio = schedule.num_timesteps // num_steps
        abar = schedule.alphas_cumprod.tolist()
        self.steps: list[_Step] = []
        for k in reversed(range(num_steps)):
            t = k * ratio
            a_t = abar[t]
            a_prev = abar[t - ratio] if t - ratio >= 0 else 1.0
            sigma = eta * ((1 - a_prev) / (1 - a_t)) ** 0.5 * (1 - a_t / a_prev) ** 0.5
            self.steps.append(
                _Step(t, a_t**0.5, (1 - a_t) ** 0.5, a_prev**0.5, max(1 - a_prev - sigma**2, 0.0) ** 0.5, sigma)
            )

    @property
    def timesteps(self) -> list[int]:
        return [s.t for s in self.steps]

    def sample(
        self,
        model: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
        x: torch.Tensor,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """Denoise x = x_T (B, ...) with model(x_t, t (B,)) -> eps_hat; returns x_0."""
        batch = x.shape[0]
        for step in self.steps:
            t = torch.full((batch,), step.t, dtype=torch.long, device=x.device)
            eps = model(x, t)
            x0 = (x - step.sqrt_one_minus_abar * eps) / step.sqrt_abar
            if self.clip_sample:
                x0 = x0.clamp(-self.clip_range, self.clip_range)
            x = step.sqrt_abar_prev * x0 + step.dir_coef * eps
            if step.sigma > 0:
                x = x + step.sigma * torch.randn(x.shape, generator=generator, device=x.device, dtype=x.dtype)
        return x
