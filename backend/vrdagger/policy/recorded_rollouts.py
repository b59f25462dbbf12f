"""Policy rollouts that keep what review and takeover need: the exact simulator state at every control step.

The active loop rolls the current policy out on Default (batched, like `evaluation.evaluate`) and keeps, per
episode and control step, the mjSTATE_INTEGRATION vector *before* the step, the action applied, and the policy's
fields (proprio, object). A takeover restores one of these states bit for bit; MC-dropout scoring recomputes the
fields from the states (`store_adapter.episode_from_store`), so what is kept here and what is scored agree.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from vrdagger.policy.evaluation import EVAL_SEED, rollout_batch
from vrdagger.policy.modeling_diffusion import DiffusionPolicy
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT


@dataclass
class RecordedRollout:
    seed: int
    difficulty: str
    states: np.ndarray  # (T, nstate) float64: the state before step t
    actions: np.ndarray  # (T, A) float64: [joint targets, ee delta (3 + 6D)] as applied
    proprio: np.ndarray  # (T, P) float32
    success: bool
    subtask_success: bool
    completion_time: float | None
    control_hz: float
    sim_signature: str
    n_joints: int

    @property
    def n_steps(self) -> int:
        return len(self.states)


@dataclass
class _Steps:
    states: list[np.ndarray] = field(default_factory=list)
    actions: list[np.ndarray] = field(default_factory=list)
    proprio: list[np.ndarray] = field(default_factory=list)


class _BatchSteps:
    """The steps of one batch, per simulation: the `StepTap` of `rollout_batch`."""

    def __init__(self, num_envs: int):
        self.envs = [_Steps() for _ in range(num_envs)]

    def __call__(
        self, active: np.ndarray, states: np.ndarray, fields: dict[str, np.ndarray], actions: np.ndarray
    ) -> None:
        for k, i in enumerate(active):
            self.envs[i].states.append(states[k])
            self.envs[i].actions.append(actions[k])
            self.envs[i].proprio.append(fields["proprio"][k])


def record_rollouts(
    policy: DiffusionPolicy,
    task: str,
    seeds: Sequence[int],
    difficulty: str = "default",
    num_envs: int = 64,
    nthread: int = 0,
    embodiment: str = DEFAULT_EMBODIMENT,
    seed: int = EVAL_SEED,
    num_inference_steps: int | None = None,
    time_limit: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[RecordedRollout]:
    """One recorded episode per seed, in the order of `seeds` (batches of `num_envs`)."""
    from vrdagger.policy.evaluation import _BatchRenderer
    from vrdagger.sim.batched import BatchedEnv

    seeds = [int(s) for s in seeds]
    if not seeds:
        return []
    num_envs = max(1, min(num_envs, len(seeds)))
    kwargs = {"time_limit": time_limit} if time_limit is not None else {}
    env = BatchedEnv(task, embodiment, num_envs=num_envs, nthread=nthread, **kwargs)
    cfg = policy.config
    renderer = _BatchRenderer(env, policy.shapes.cameras, policy.shapes.image_size) if cfg.uses_images else None
    policy.eval()
    generator = torch.Generator(device=policy.device).manual_seed(seed)
    out: list[RecordedRollout] = []
    try:
        for start in range(0, len(seeds), num_envs):
            batch = seeds[start : start + num_envs]
            padded = batch + [batch[-1]] * (num_envs - len(batch))  # a short last batch repeats its last seed
            collected = _BatchSteps(num_envs)
            rollout_batch(policy, env, renderer, padded, difficulty, generator, num_inference_steps, collected)
            steps = collected.envs
            info = env.info()
            for i, s in enumerate(batch):
                ct = float(info["completion_time"][i])
                out.append(
                    RecordedRollout(
                        seed=s,
                        difficulty=difficulty,
                        states=np.stack(steps[i].states),
                        actions=np.stack(steps[i].actions),
                        proprio=np.stack(steps[i].proprio),
                        success=bool(info["success"][i]),
                        subtask_success=bool(info["subtask_success"][i]),
                        completion_time=None if math.isnan(ct) else ct,
                        control_hz=1.0 / env.control_dt,
                        sim_signature=env.template.signature,
                        n_joints=env.layout.n_joints,
                    )
                )
            if progress is not None:
                progress(len(out), len(seeds))
    finally:
        if renderer is not None:
            renderer.close()
    return out
