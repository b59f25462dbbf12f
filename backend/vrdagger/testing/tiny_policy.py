"""A tiny trained policy for the suites (Valve unless asked): the "tiny" preset's state policy, 2 epochs on 4
scripted expert demos (seed 0). It fails the task, which is what review and takeovers need; it trains in seconds."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from vrdagger.policy.demos import Demos
    from vrdagger.policy.training import TrainResult


def train_tiny_valve_policy(run_dir: Path) -> tuple[TrainResult, Demos]:
    return train_tiny_policy(run_dir, "valve")


def train_tiny_policy(run_dir: Path, task: str) -> tuple[TrainResult, Demos]:
    """Train it on `task` into `run_dir` (one torch thread): (the training's result, the demos it learnt from)."""
    import torch

    from vrdagger.policy.configuration_diffusion import DiffusionConfig
    from vrdagger.policy.demos import collect_expert_demos
    from vrdagger.policy.training import train

    torch.set_num_threads(1)
    demos = collect_expert_demos(task, 4, seed=0, num_envs=4, nthread=1)
    return train(DiffusionConfig.preset("tiny", epochs=2), demos.episodes, run_dir, resume=False), demos
