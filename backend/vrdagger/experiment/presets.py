"""The experiment's presets: what one run trains, collects and evaluates, and how much.

`paper` follows the paper (Pan, Drawer, Valve; RGB + proprioception; the paper preset's epochs; 256 evaluation
environments; 3 seeds) and is meant for a GPU worker. `quick` fits 2 CPU cores (state observations, Valve and
Drawer, every configuration, 3 seeds, 200 evaluation episodes per difficulty, a fixed gradient-step budget per
model, the Default / Hard ranges calibrated first). `tiny` is the same pipeline in minutes, for the test.

Configurations (the paper's Table I): BC on 50 / 100 / 150 demonstrations; HIL and Corrective starting from
BC 50 with one round (50 + 50) and two rounds (50 + 100) of corrections collected on Default.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

# the paper's BC 50 success rates (%), Default / Hard: what calibration aims the ranges at (+- CALIBRATION_TOLERANCE)
PAPER_BC50 = {"pan": (49.0, 18.0), "drawer": (87.0, 53.0), "valve": (84.0, 54.0)}
CALIBRATION_TOLERANCE = 10.0  # points


@dataclass(frozen=True)
class Calibration:
    """How the range scales are searched: bisection on the scale of each difficulty's ranges, BC 50 (seed 0)
    evaluated on `episodes` held-out starts per candidate, at most `max_trials` candidates per difficulty, until
    one lands within `aim` points of the target. `aim` is tighter than the tolerance (CALIBRATION_TOLERANCE) a
    calibration is judged by because only seed 0 is calibrated: Valve's shipped Default gave seed 0's BC 50 93 %
    (within 10 of 84, so the search stopped there) and seed 1's 99.5 %, which left 3 failures in 768 rollouts to
    correct."""

    episodes: int = 200
    max_trials: int = 6
    scale_lo: float = 0.25
    scale_hi: float = 4.0
    aim: float = 4.0  # points


@dataclass(frozen=True)
class ExperimentPreset:
    name: str
    tasks: tuple[str, ...]
    seeds: tuple[int, ...]
    train: dict[str, Any]  # the policy's DiffusionConfig preset (and overrides), the same for every model
    # optimiser steps of every model: this many epochs of the base BC model (None: the preset's epochs)
    budget_epochs: int | None
    demo_counts: tuple[int, ...] = (50, 100, 150)
    base_demos: int = 50  # the BC model HIL and Corrective start from
    rounds: tuple[int, ...] = (1, 2)  # 50 + 50 and 50 + 100
    methods: tuple[str, ...] = ("hil", "corrective")
    eval_episodes: int = 200  # per difficulty per model
    eval_envs: int = 50
    # one round's collection (`RoundBudgets`, `LoopSettings`)
    corrections_per_round: int = 50
    reviews_per_batch: int = 25
    rollouts_per_batch: int = 64
    rollout_unit: int = 16
    n_passes: int = 10
    max_batches: int = 12
    calibrate: bool = False
    calibration: Calibration = field(default_factory=Calibration)
    signal_successes: int = 25  # successful rollouts scored for the AUROC, per task and seed
    worker_concurrency: int = 1
    nthread: int = 1  # simulation threads per job
    train_device: str = "cpu"  # BC training jobs' torch device ("auto": cuda where the worker has a GPU)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @property
    def configurations(self) -> list[str]:
        """Model names in Table I's order: bc50, bc100, bc150, hil-r1, hil-r2, corrective-r1, corrective-r2."""
        return [f"bc{n}" for n in self.demo_counts] + [f"{m}-r{r}" for m in self.methods for r in self.rounds]


PRESETS: dict[str, ExperimentPreset] = {
    "paper": ExperimentPreset(
        name="paper",
        tasks=("pan", "drawer", "valve"),
        seeds=(0, 1, 2),
        train={"preset": "paper"},
        budget_epochs=None,
        eval_episodes=256,
        eval_envs=256,
        worker_concurrency=1,
        nthread=0,
        signal_successes=50,
        train_device="auto",
    ),
    "quick": ExperimentPreset(
        name="quick",
        tasks=("valve", "drawer"),
        seeds=(0, 1, 2),
        train={"preset": "cpu-small"},
        # 300 epochs of BC 50: the policy benchmark's state policy reached 88 % / 45 % (Default / Hard) on Valve
        # with it (paper BC 50: 84 / 54); 150 epochs left BC 50 at 45 % on Default, ranges notwithstanding (the
        # first quick calibration), so the budget, not the ranges, was what kept it off the paper's point
        budget_epochs=300,
        eval_episodes=200,
        eval_envs=50,
        calibrate=True,
    ),
    "tiny": ExperimentPreset(
        name="tiny",
        tasks=("valve",),
        seeds=(0, 1),
        train={"preset": "tiny"},
        budget_epochs=2,
        demo_counts=(4, 6, 8),
        base_demos=4,
        eval_episodes=4,
        eval_envs=4,
        corrections_per_round=2,
        reviews_per_batch=3,
        rollouts_per_batch=4,
        rollout_unit=2,
        n_passes=2,
        max_batches=4,
        calibrate=True,
        calibration=Calibration(episodes=4, max_trials=2),
        signal_successes=2,
        worker_concurrency=2,
    ),
}


def preset_named(name: str) -> ExperimentPreset:
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown experiment preset {name!r}; known: {', '.join(PRESETS)}") from None
