"""Conditional 1D temporal U-Net (Diffusion Policy's ConditionalUnet1D) with FiLM and dropout.

Input: a noisy action chunk x in R^(B x H x A) (convolved over time, actions as channels), the diffusion timestep
k and the global condition c (observation features of the last n_obs_steps). Each residual block is

    h = Conv1dBlock(x)                       Conv1d -> GroupNorm -> Mish
    h = gamma(e) * h + beta(e)               FiLM, (gamma, beta) = Linear(Mish(e)), e = [emb(k), c]
    h = Dropout_p(h)                         trained in; switchable on at inference (MC dropout)
    h = Conv1dBlock(h)
    out = h + Conv1d_1x1(x)                  (identity when the widths agree)

Down path: two blocks per width and a strided convolution between widths; a middle pair at the widest; the up
path mirrors it with skip connections; a final Conv1dBlock and a 1x1 convolution back to A channels. The horizon
is halved len(down_dims) - 1 times, so it must be a multiple of 2^(len(down_dims) - 1).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import cast

import torch
import torch.nn.functional as F
from torch import nn

from vrdagger.policy.activations import Mish, mish
from vrdagger.policy.dropout import SwitchableDropout


class SinusoidalPosEmb(nn.Module):
    freqs: torch.Tensor  # a buffer

    def __init__(self, dim: int) -> None:
        super().__init__()
        half = dim // 2
        freqs = torch.exp(torch.arange(half) * -(math.log(10000) / (half - 1)))
        self.register_buffer("freqs", freqs, persistent=False)

    def forward(self, k: torch.Tensor) -> torch.Tensor:
        arg = k.float()[:, None] * self.freqs[None]
        return torch.cat([arg.sin(), arg.cos()], dim=-1)


SMALL = 512  # B * L at or below which a convolution as one GEMM beats PyTorch's CPU kernels (measured)


def gemm_path(x: torch.Tensor) -> bool:
    return x.device.type == "cpu" and x.shape[0] * x.shape[2] <= SMALL


def time_windows(x: torch.Tensor, k: int, stride: int = 1) -> torch.Tensor:
    """im2col, time-major: (B, C, L) -> (B * L_out, k * C), row (b, t) = x[b, :, t*stride - k//2 + j] for j < k,
    zero outside. Gathering from (B, L, C) copies contiguous runs of C values, which is faster per convolution than
    unfolding the (B, C, L) layout (docs/policy.md, "Numbers")."""
    b, c, _ = x.shape
    rows = x.transpose(1, 2)  # (B, L, C)
    if k > 1:
        rows = F.pad(rows, (0, 0, k // 2, k // 2)).unfold(1, k, stride).transpose(2, 3)  # (B, L_out, k, C)
    elif stride > 1:
        rows = rows[:, ::stride]
    return rows.reshape(-1, k * c)


def channel_major(out: torch.Tensor, b: int) -> torch.Tensor:
    """GEMM output (B * L, C) -> (B, C, L), contiguous: GroupNorm on the strided view is slower than the copy and the
    norm together."""
    return out.view(b, -1, out.shape[1]).transpose(1, 2).contiguous()


def cached_layout(module: Conv1d | Upsample1d, build: Callable[[torch.Tensor], torch.Tensor]) -> torch.Tensor:
    """build(weight) -> the weight in a GEMM layout; without autograd kept until the weight changes."""
    if torch.is_grad_enabled() and module.weight.requires_grad:
        return build(module.weight)
    key = (module.weight.data_ptr(), module.weight._version)
    cached = getattr(module, "_gemm_weight", None)
    if cached is None or cached[0] != key:
        cached = (key, build(module.weight.detach()).contiguous())
        module._gemm_weight = cached
    return cached[1]


class Conv1d(nn.Conv1d):
    """nn.Conv1d ('same' padding, any stride) that runs small inputs as one matrix product (im2col + addmm).

    PyTorch's CPU convolution loops over the batch for small inputs, so a batch of MC-dropout passes costs nearly as
    much as that many single passes; here every row of B x L goes through one GEMM, with the same weights and
    result, against the weight laid out (k x C_in, C_out), k-major (row j * C_in + c is tap j of input channel c).
    A layer without a bias takes PyTorch's kernel."""

    _gemm_weight: tuple[tuple[int, int], torch.Tensor]  # (weight version, GEMM layout), set by cached_layout

    def forward(self, input: torch.Tensor) -> torch.Tensor:
        if self.bias is None or not gemm_path(input):
            return super().forward(input)
        k = self.kernel_size[0]
        weight = cached_layout(self, lambda w: w.permute(2, 1, 0).reshape(k * self.in_channels, self.out_channels))
        out = torch.addmm(self.bias, time_windows(input, k, self.stride[0]), weight)
        return channel_major(out, input.shape[0])


class Upsample1d(nn.ConvTranspose1d):
    """nn.ConvTranspose1d(c, c, 4, stride 2, padding 1), the U-Net's upsampling, as one GEMM for small inputs.

    Output 2j takes taps 1 and 3 from inputs j and j - 1, output 2j + 1 taps 2 and 0 from inputs j and j + 1: both
    phases are one product of the 3-wide windows (x[j-1], x[j], x[j+1]) with the weight (3 C_in, 2 C_out) whose
    blocks are [[W3, 0], [W1, W2], [0, W0]]; row j of the result holds outputs 2j and 2j + 1, already interleaved.
    PyTorch's CPU kernel for this layer is several times slower at MC-dropout batch sizes (docs/policy.md,
    "Numbers")."""

    _gemm_weight: tuple[tuple[int, int], torch.Tensor]  # (weight version, GEMM layout), set by cached_layout

    def __init__(self, channels: int) -> None:
        super().__init__(channels, channels, 4, 2, 1)

    @staticmethod
    def _phases(w: torch.Tensor) -> torch.Tensor:
        zero = torch.zeros_like(w[:, :, 0])
        taps = [w[:, :, i] for i in range(4)]  # (C_in, C_out) each
        return torch.cat(
            [torch.cat([taps[3], zero], 1), torch.cat([taps[1], taps[2]], 1), torch.cat([zero, taps[0]], 1)], 0
        )

    def forward(self, input: torch.Tensor, output_size: list[int] | None = None) -> torch.Tensor:
        if output_size is not None or self.bias is None or not gemm_path(input):
            return super().forward(input, output_size)
        out = torch.addmm(self.bias.repeat(2), time_windows(input, 3), cached_layout(self, self._phases))
        return channel_major(out.view(-1, self.out_channels), input.shape[0])


class Conv1dBlock(nn.Sequential):
    def __init__(self, c_in: int, c_out: int, kernel: int, groups: int) -> None:
        super().__init__(Conv1d(c_in, c_out, kernel, padding=kernel // 2), nn.GroupNorm(groups, c_out), Mish())


class ConditionalResidualBlock1D(nn.Module):
    """Residual block; its FiLM parameters (B, 2 * c_out) come precomputed from the U-Net's shared FiLM layer."""

    def __init__(self, c_in: int, c_out: int, kernel: int, groups: int, dropout: float) -> None:
        super().__init__()
        self.block0 = Conv1dBlock(c_in, c_out, kernel, groups)
        self.block1 = Conv1dBlock(c_out, c_out, kernel, groups)
        self.dropout = SwitchableDropout(dropout)
        self.residual = Conv1d(c_in, c_out, 1) if c_in != c_out else nn.Identity()
        self.c_out = c_out

    def forward(self, x: torch.Tensor, film: torch.Tensor) -> torch.Tensor:
        h = self.block0(x)
        film = film.unsqueeze(-1)
        h = self.dropout(torch.addcmul(film[:, self.c_out :], film[:, : self.c_out], h))
        return self.block1(h) + self.residual(x)


class ConditionalUnet1D(nn.Module):
    """See the module docstring. The FiLM layers of all blocks are one Linear on Mish([emb(k), c]) (the same maps
    as one Linear per block), split as W_k Mish(emb(k)) + W_c Mish(c) + b: `prepare(global_cond)` computes the
    observation part once per chunk, so a DDIM step only adds the timestep part."""

    def __init__(
        self,
        action_dim: int,
        global_cond_dim: int,
        down_dims: tuple[int, ...],
        kernel_size: int = 5,
        n_groups: int = 8,
        step_embed_dim: int = 64,
        dropout: float = 0.0,
    ) -> None:
        super().__init__()
        self.step_encoder = nn.Sequential(
            SinusoidalPosEmb(step_embed_dim),
            nn.Linear(step_embed_dim, 4 * step_embed_dim),
            nn.Mish(),
            nn.Linear(4 * step_embed_dim, step_embed_dim),
        )
        self.step_embed_dim = step_embed_dim
        dims = (action_dim, *down_dims)
        pairs = list(zip(dims[:-1], dims[1:], strict=True))

        def block(c_in: int, c_out: int) -> ConditionalResidualBlock1D:
            return ConditionalResidualBlock1D(c_in, c_out, kernel_size, n_groups, dropout)

        self.down = nn.ModuleList()
        for i, (c_in, c_out) in enumerate(pairs):
            last = i == len(pairs) - 1
            self.down.append(
                nn.ModuleList(
                    [
                        block(c_in, c_out),
                        block(c_out, c_out),
                        Conv1d(c_out, c_out, 3, 2, 1) if not last else nn.Identity(),
                    ]
                )
            )
        mid = down_dims[-1]
        self.mid = nn.ModuleList([block(mid, mid), block(mid, mid)])
        self.up = nn.ModuleList()
        for c_in, c_out in reversed(pairs[1:]):  # the skip of the widest stage joins first; every stage upsamples
            self.up.append(nn.ModuleList([block(2 * c_out, c_in), block(c_in, c_in), Upsample1d(c_in)]))
        self.final = nn.Sequential(
            Conv1dBlock(down_dims[0], down_dims[0], kernel_size, n_groups), Conv1d(down_dims[0], action_dim, 1)
        )
        self.blocks = [m for m in self.modules() if isinstance(m, ConditionalResidualBlock1D)]
        self.film_sizes = [2 * b.c_out for b in self.blocks]
        self.film = nn.Linear(step_embed_dim + global_cond_dim, sum(self.film_sizes))

    def film_cond(self, global_cond: torch.Tensor) -> torch.Tensor:
        """The observation part of every block's FiLM parameters, bias included: (B, sum 2 c_out)."""
        w = self.film.weight[:, self.step_embed_dim :]
        return F.linear(mish(global_cond), w, self.film.bias)

    def film_step(self, k: torch.Tensor) -> torch.Tensor:
        """The timestep part: (len(k), sum 2 c_out)."""
        return F.linear(mish(self.step_encoder(k)), self.film.weight[:, : self.step_embed_dim])

    def forward_film(self, x: torch.Tensor, film: torch.Tensor) -> torch.Tensor:
        films = iter(film.split(self.film_sizes, dim=1))
        h = x.transpose(1, 2)
        skips = []
        for stage in self.down:
            res0, res1, down = cast(nn.ModuleList, stage)  # ModuleList yields Module: each stage is a ModuleList
            h = res1(res0(h, next(films)), next(films))
            skips.append(h)
            h = down(h)
        for res in self.mid:
            h = res(h, next(films))
        for stage in self.up:
            res0, res1, up = cast(nn.ModuleList, stage)
            h = torch.cat([h, skips.pop()], dim=1)
            h = up(res1(res0(h, next(films)), next(films)))
        return self.final(h).transpose(1, 2)

    def forward(self, x: torch.Tensor, k: torch.Tensor, global_cond: torch.Tensor) -> torch.Tensor:
        """x (B, H, A), k (B,), global_cond (B, G) -> predicted noise (B, H, A)."""
        return self.forward_film(x, self.film_cond(global_cond) + self.film_step(k))

    def prepare(self, global_cond: torch.Tensor):
        """eps(x, k) for a fixed condition: the observation part of FiLM computed once (for DDIM)."""
        film_c = self.film_cond(global_cond)

        def eps(x: torch.Tensor, k: torch.Tensor) -> torch.Tensor:
            return self.forward_film(x, film_c + self.film_step_cached(int(k[0])))

        return eps

    def film_step_cached(self, k: int) -> torch.Tensor:
        """film_step for one timestep, (1, sum 2 c_out): a function of the weights alone, so without autograd it is
        kept across chunks (DDIM visits the same few timesteps every time) until a weight changes. Recomputing it
        reads the whole FiLM weight per step, a visible share of a chunk's time."""
        if torch.is_grad_enabled():
            return self.film_step(torch.tensor([k], device=self.film.weight.device))
        weights = (*self.step_encoder.parameters(), self.film.weight)
        version = tuple((w.data_ptr(), w._version) for w in weights)
        if getattr(self, "_film_steps_version", None) != version:
            self._film_steps_version, self._film_steps = version, {}
        if k not in self._film_steps:
            self._film_steps[k] = self.film_step(torch.tensor([k], device=self.film.weight.device))
        return self._film_steps[k]
