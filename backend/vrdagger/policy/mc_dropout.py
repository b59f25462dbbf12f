"""MC-dropout uncertainty (paper, eq. uncertainty): u_t = (1/D) sum_d Var_i[tau_hat^(i)_{t,d}], i = 1..N.

For each observation history the policy is sampled N times (N = 10 in the paper) with every dropout layer on.
The N passes run as *one* batched call of N x B rows, pass-major (row i * B + b is pass i of item b):

* the encoder's deterministic trunk (the ResNets) runs once on the B items and its features are repeated, the
  dropout-carrying head and the U-Net run on the N x B rows, and DDIM runs once for all of them;
* every pass starts from the *same* initial noise x_T (per item) and DDIM is deterministic (eta = 0), so the
  spread among passes comes from the dropout masks and not from the sampler. `sampler_noise=True` draws a fresh
  x_T per pass instead (the variance then adds the sampler's);
* each pass keeps its dropout masks for its whole DDIM trajectory (`masks="pass"`, the default): pass i is one
  thinned network, a sample of the approximate posterior, and its chunk is that network's prediction.
  `masks="step"` draws fresh masks at every network evaluation instead, as dropout layers do in training.

The variance is the population variance over the N passes, in the normalised action space used for training,
averaged over the D action dimensions of either the first executed action (horizon index n_obs_steps - 1, the
action for step t itself; `over="first"`) or of the whole predicted chunk (`over="chunk"`). With dropout off or
p = 0 every pass is identical and u_t = 0 exactly.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import torch

from vrdagger.policy.dataset import observation_windows
from vrdagger.policy.dropout import MASK_MODES
from vrdagger.policy.modeling_diffusion import DiffusionPolicy, Obs


class MCDropoutScorer:
    def __init__(
        self,
        policy: DiffusionPolicy,
        n_passes: int | None = None,
        over: str | None = None,
        sampler_noise: bool | None = None,
        num_steps: int | None = None,
        seed: int = 0,
        masks: str | None = None,
    ) -> None:
        cfg = policy.config
        self.policy = policy
        self.n_passes = n_passes or cfg.mc_passes
        self.over = over or cfg.mc_over
        self.masks = masks or cfg.mc_masks
        self.sampler_noise = cfg.mc_sampler_noise if sampler_noise is None else sampler_noise
        self.num_steps = num_steps
        self.seed = seed
        if self.over not in ("first", "chunk"):
            raise ValueError(f"over must be 'first' or 'chunk', got {self.over!r}")
        if self.masks not in MASK_MODES:
            raise ValueError(f"masks must be one of {MASK_MODES}, got {self.masks!r}")
        if self.n_passes < 2:
            raise ValueError("MC dropout needs at least 2 passes")

    @torch.inference_mode()
    def sample_passes(self, obs: Obs, generator: torch.Generator | None = None) -> torch.Tensor:
        """Normalised chunks of the N passes: (N, B, H, A), one batched forward."""
        policy, n = self.policy, self.n_passes
        was_training = policy.training
        policy.eval()
        try:
            prepared = policy.prepare_obs(obs)
            b = prepared["proprio"].shape[0]
            features = policy.encoder.trunk(prepared)
            features = {k: v.repeat(n, *([1] * (v.dim() - 1))) for k, v in features.items()}
            if self.sampler_noise:
                noise = policy.initial_noise(n * b, generator)
            else:
                noise = policy.initial_noise(b, generator).repeat(n, 1, 1)
            with policy.mc_dropout(True, masks=self.masks):
                cond = policy.encoder.head(features)
                chunks = policy.sample_normalized(cond, noise, self.num_steps, generator)
        finally:
            policy.train(was_training)
        return chunks.reshape(n, b, *chunks.shape[1:])

    def uncertainty_from_passes(self, chunks: torch.Tensor) -> torch.Tensor:
        """(N, B, H, A) -> u (B,)."""
        var = chunks.var(dim=0, unbiased=False)  # (B, H, A)
        if self.over == "first":
            var = var[:, self.policy.config.n_obs_steps - 1]
        return var.flatten(1).mean(dim=1)

    def score(self, obs: Obs, generator: torch.Generator | None = None) -> torch.Tensor:
        """u for a batch of observation histories (B, To, ...) -> (B,)."""
        return self.uncertainty_from_passes(self.sample_passes(obs, generator))

    def score_episode(
        self,
        episode: Mapping[str, np.ndarray],
        batch_size: int = 64,
        progress: Callable[[int, int], None] | None = None,
    ) -> np.ndarray:
        """The trace u_t over an episode (T,): every step's history, edge-padded at the start like training.

        `episode` holds per-step arrays ('proprio' (T, P), 'object' (T, K), 'image.<cam>' (T, H, W, 3)); actions
        are not needed. Deterministic for a given `seed`."""
        keys = self.policy.obs_keys()
        missing = [k for k in keys if k not in episode]
        if missing:
            raise KeyError(f"episode lacks {', '.join(missing)} (obs_mode {self.policy.config.obs_mode!r})")
        length = len(episode["proprio"])
        generator = torch.Generator(device=self.policy.device).manual_seed(self.seed)
        trace = np.empty(length, dtype=np.float64)
        devices = [self.policy.device] if self.policy.device.type == "cuda" else []
        with torch.random.fork_rng(devices=devices):  # dropout masks come from the global RNG: seed it locally
            torch.manual_seed(self.seed)
            for start in range(0, length, batch_size):
                steps = np.arange(start, min(start + batch_size, length))
                obs = observation_windows(episode, keys, steps, self.policy.config.n_obs_steps)
                trace[steps] = self.score(obs, generator).double().cpu().numpy()
                if progress is not None:
                    progress(int(steps[-1]) + 1, length)
        return trace
