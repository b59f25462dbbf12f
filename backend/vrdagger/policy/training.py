"""Training loop: AdamW + warm-up/cosine LR + EMA, checkpoints every K epochs, resume, deterministic per seed.

`train(config, episodes, run_dir)` trains a `DiffusionPolicy` and writes into `run_dir`:

    last.pt     the full training state (see `checkpoint`), rewritten every `checkpoint_every` epochs and at the end
    policy.pt   the final inference checkpoint (weights, EMA weights, config, shapes, history; no optimiser)

Resume: if `run_dir/last.pt` exists (and `resume=True`) the run continues from it: weights, EMA, optimiser,
LR schedule, epoch/step counters and both random-number states are restored, so a run killed at any moment and
resumed ends with the same step count and, on the same machine and thread count, the same weights bit for bit as
a run that was never interrupted. The checkpoint's config must agree with the requested one on every architecture
field and the data on its shapes (the differences are listed otherwise); training knobs such as `epochs` may change
(training longer is resuming with more epochs).

Determinism: the model is initialised after `torch.manual_seed(seed)`; batches, diffusion timesteps, noise and
augmentation come from one `torch.Generator(seed)`; dropout from the global RNG, seeded likewise.

Progress goes to a `TrainingCallback` (no-op by default; a tqdm bar when `progress_bar=True`): the database adapter
implements the same three methods.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from vrdagger.policy.checkpoint import (
    CheckpointError,
    check_compatible,
    load_checkpoint,
    save_checkpoint,
)
from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.dataset import Episode, EpisodeDataset
from vrdagger.policy.ema import EMA
from vrdagger.policy.modeling_diffusion import DiffusionPolicy

LAST = "last.pt"
FINAL = "policy.pt"


@dataclass
class EpochReport:
    epoch: int  # epochs completed (1-based)
    epochs: int
    step: int
    total_steps: int
    loss: float
    lr: float
    epoch_time_s: float
    samples_per_s: float


class TrainingCallback:
    """Override what you need. Raising from a method stops training (after the last checkpoint)."""

    def on_start(
        self,
        run_dir: Path,
        config: DiffusionConfig,
        resumed_from_epoch: int,
        total_epochs: int,
        dataset: dict[str, int],
    ) -> None:
        pass

    def on_epoch(self, report: EpochReport) -> None:
        pass

    def on_checkpoint(self, path: Path, epoch: int, step: int, loss: float, final: bool) -> None:
        pass


class _Callbacks(TrainingCallback):
    def __init__(self, callbacks: Sequence[TrainingCallback]) -> None:
        self.callbacks = list(callbacks)

    def on_start(self, run_dir, config, resumed_from_epoch, total_epochs, dataset) -> None:
        for cb in self.callbacks:
            cb.on_start(run_dir, config, resumed_from_epoch, total_epochs, dataset)

    def on_epoch(self, report: EpochReport) -> None:
        for cb in self.callbacks:
            cb.on_epoch(report)

    def on_checkpoint(self, path: Path, epoch: int, step: int, loss: float, final: bool) -> None:
        for cb in self.callbacks:
            cb.on_checkpoint(path, epoch, step, loss, final)


class TqdmCallback(TrainingCallback):
    def __init__(self) -> None:
        self.bar = None

    def on_start(self, run_dir, config, resumed_from_epoch, total_epochs, dataset) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=total_epochs, initial=resumed_from_epoch, desc="train", unit="epoch")

    def on_epoch(self, report: EpochReport) -> None:
        if self.bar is not None:
            self.bar.set_postfix(loss=f"{report.loss:.4f}", lr=f"{report.lr:.1e}", sps=f"{report.samples_per_s:.0f}")
            self.bar.update(1)
            if report.epoch == report.epochs:
                self.bar.close()


@dataclass
class TrainResult:
    run_dir: Path
    final_checkpoint: Path
    epochs: int
    steps: int
    resumed_from_epoch: int
    loss_history: list[float] = field(default_factory=list)
    samples_per_s: float = 0.0
    wall_s: float = 0.0


def lr_lambda(warmup: int, total: int):
    def fn(step: int) -> float:
        if step < warmup:
            return (step + 1) / warmup
        progress = (step - warmup) / max(1, total - warmup)
        return 0.5 * (1 + math.cos(math.pi * min(progress, 1.0)))

    return fn


def build_policy(config: DiffusionConfig, dataset: EpisodeDataset) -> DiffusionPolicy:
    torch.manual_seed(config.seed)
    policy = DiffusionPolicy(config, dataset.shapes)
    policy.normalizer.fit(dataset.normalizer_data())
    return policy


def train(
    config: DiffusionConfig,
    episodes: Sequence[Episode] | EpisodeDataset,
    run_dir: str | Path,
    *,
    resume: bool = True,
    callbacks: Sequence[TrainingCallback] = (),
    progress_bar: bool = False,
    device: str | torch.device = "cpu",
    meta: dict[str, Any] | None = None,
) -> TrainResult:
    """Train (or resume) a policy on `episodes`; see the module docstring. Raises DatasetError / CheckpointError."""
    t_start = time.perf_counter()
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    dataset = episodes if isinstance(episodes, EpisodeDataset) else EpisodeDataset(episodes, config)
    cbs = _Callbacks([*callbacks, *([TqdmCallback()] if progress_bar else [])])

    policy = build_policy(config, dataset).to(device)
    ema = EMA(policy, config.ema_power, config.ema_max_decay)
    optimizer = torch.optim.AdamW(policy.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    steps_per_epoch = math.ceil(len(dataset) / config.batch_size)
    total_steps = steps_per_epoch * config.epochs
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lr_lambda(config.warmup_steps, total_steps))
    generator = torch.Generator().manual_seed(config.seed)
    torch.manual_seed(config.seed)
    history: dict[str, list[float]] = {"loss": [], "lr": [], "epoch_time_s": []}
    epoch = step = 0

    last = run_dir / LAST
    if resume and last.exists():
        ckpt = load_checkpoint(last)
        check_compatible(ckpt, config, dataset.shapes, where=str(last))
        policy.load_state_dict(ckpt["model"])
        ema.load_state_dict({"model": ckpt["ema"], "step": ckpt["ema_step"]})
        optimizer.load_state_dict(ckpt["optimizer"])
        scheduler.load_state_dict(ckpt["lr_scheduler"])
        scheduler.lr_lambdas = [lr_lambda(config.warmup_steps, total_steps)]  # the requested epochs count
        torch.set_rng_state(ckpt["rng"]["torch"])
        generator.set_state(ckpt["rng"]["generator"])
        epoch, step, history = int(ckpt["epoch"]), int(ckpt["step"]), ckpt["history"]
        if ckpt["dataset"]["windows"] != len(dataset):
            raise CheckpointError(
                f"{last}: was trained on {ckpt['dataset']['windows']} windows, "
                f"this dataset has {len(dataset)}; use a new run directory"
            )
    resumed_from = epoch
    dataset_info = {"episodes": dataset.n_episodes, "steps": dataset.n_steps, "windows": len(dataset)}
    cbs.on_start(run_dir, config, resumed_from, config.epochs, dataset_info)

    def payload(full: bool) -> dict[str, Any]:
        out: dict[str, Any] = {
            "config": config.to_dict(),
            "shapes": dataset.shapes.to_dict(),
            "model": policy.state_dict(),
            "ema": ema.model.state_dict(),
            "ema_step": ema.step,
            "epoch": epoch,
            "step": step,
            "history": history,
            "dataset": dataset_info,
            "meta": dict(meta or {}),
        }
        if full:
            out.update(
                optimizer=optimizer.state_dict(),
                lr_scheduler=scheduler.state_dict(),
                rng={"torch": torch.get_rng_state(), "generator": generator.get_state()},
            )
        return out

    train_time = 0.0
    samples = 0
    policy.train()
    while epoch < config.epochs:
        t0 = time.perf_counter()
        order = torch.randperm(len(dataset), generator=generator)
        losses = torch.zeros(steps_per_epoch)
        for i in range(steps_per_epoch):
            ids = order[i * config.batch_size : (i + 1) * config.batch_size]
            loss = policy.compute_loss(dataset.batch(ids), generator)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if config.grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(policy.parameters(), config.grad_clip)
            optimizer.step()
            scheduler.step()
            ema.update(policy)
            losses[i] = loss.detach()
            step += 1
        epoch += 1
        dt = time.perf_counter() - t0
        train_time += dt
        samples += len(dataset)
        history["loss"].append(float(losses.mean()))
        history["lr"].append(float(scheduler.get_last_lr()[0]))
        history["epoch_time_s"].append(dt)
        report = EpochReport(
            epoch, config.epochs, step, total_steps, history["loss"][-1], history["lr"][-1], dt, len(dataset) / dt
        )
        if epoch % config.checkpoint_every == 0 or epoch == config.epochs:
            save_checkpoint(last, payload(full=True))
            cbs.on_checkpoint(last, epoch, step, report.loss, False)
        cbs.on_epoch(report)

    final = save_checkpoint(run_dir / FINAL, payload(full=False))
    cbs.on_checkpoint(final, epoch, step, history["loss"][-1] if history["loss"] else float("nan"), True)
    return TrainResult(
        run_dir,
        final,
        epoch,
        step,
        resumed_from,
        list(history["loss"]),
        samples / train_time if train_time else 0.0,
        time.perf_counter() - t_start,
    )
