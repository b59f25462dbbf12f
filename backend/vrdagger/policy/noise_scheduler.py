"""DDPM forward process (Ho et al. 2020): the noise schedule and the training corruption.

With betas b_1..b_T and abar_t = prod_{s<=t} (1 - b_s), a clean action chunk x_0 is corrupted as

    x_t = sqrt(abar_t) x_0 + sqrt(1 - abar_t) eps,    eps ~ N(0, I),

and the network is trained to predict eps from (x_t, t, observation features) with an MSE loss (paper, Sec. Policy
Learning). The default "squaredcos_cap_v2" schedule is the cosine schedule of Nichol & Dhariwal (2021) that
Diffusion Policy uses: abar(t) = cos^2(((t/T) + s) / (1 + s) * pi / 2), s = 0.008, betas capped at 0.999.
"""

from __future__ import annotations

import math

import torch


def make_betas(num_timesteps: int, schedule: str, beta_start: float = 1e-4, beta_end: float = 2e-2) -> torch.Tensor:
    if schedule == "linear":
        return torch.linspace(beta_start, beta_end, num_timesteps, dtype=torch.float64)
    if schedule == "squaredcos_cap_v2":

        def abar(t: float) -> float:
            return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2

        return torch.tensor(
            [min(1 - abar((i + 1) / num_timesteps) / abar(i / num_timesteps), 0.999) for i in range(num_timesteps)],
            dtype=torch.float64,
        )
    raise ValueError(f"unknown beta schedule {schedule!r}")


class DDPMSchedule:
    """The schedule's constants, in float64 on the CPU; `add_noise` casts to the data's dtype and device."""

    def __init__(
        self,
        num_timesteps: int = 100,
        schedule: str = "squaredcos_cap_v2",
        beta_start: float = 1e-4,
        beta_end: float = 2e-2,
    ) -> None:
        self.num_timesteps = num_timesteps
        self.betas = make_betas(num_timesteps, schedule, beta_start, beta_end)
        self.alphas_cumprod = torch.cumprod(1.0 - self.betas, dim=0)

    def add_noise(self, x0: torch.Tensor, noise: torch.Tensor, timesteps: torch.Tensor) -> torch.Tensor:
        """x_t for a batch: x0, noise (B, ...), timesteps (B,) integers in [0, T)."""
        abar = self.alphas_cumprod.to(device=x0.device, dtype=x0.dtype)[timesteps]
        shape = (-1,) + (1,) * (x0.dim() - 1)
        return abar.sqrt().view(shape) * x0 + (1 - abar).sqrt().view(shape) * noise

    def sample_timesteps(
        self, batch: int, generator: torch.Generator | None = None, device: torch.device | str = "cpu"
    ) -> torch.Tensor:
        return torch.randint(0, self.num_timesteps, (batch,), generator=generator, device=device)
