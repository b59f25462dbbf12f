"""Calibration of a task's Default and Hard initial-state ranges (never the policy) to the paper's operating point.

The comparison means something only where BC on the base demonstrations leaves failures to correct. So, per task,
range scales (`sim.tasks.ranges`) are searched by bisection in log scale, per difficulty, until BC's success lands
within the aim of the paper's BC 50 (`PAPER_BC50`) or the trials are spent; the closest scale is kept. Success
falls as the ranges widen, so a success above the target widens them, one below narrows them. Default's candidates
are judged by the BC 50 the cells would train there (demonstrations recorded at that scale: `Runner.calibrate`),
Hard's by the BC 50 of the chosen Default. Candidates are evaluated on
starts of their own (seeds from `CALIBRATION_SEED`), never the held-out starts every model is evaluated on.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

from vrdagger.experiment.presets import CALIBRATION_TOLERANCE, Calibration
from vrdagger.sim.tasks.ranges import RANGES_ENV, Overlay, write_overlay

CALIBRATION_SEED = 1_500_000


@contextmanager
def sampling_from(path: Path, overlay: Overlay):
    """This process samples from `overlay` (written to `path`) for the length of the block."""
    write_overlay(path, overlay)
    before = os.environ.get(RANGES_ENV)
    os.environ[RANGES_ENV] = str(path)
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(RANGES_ENV, None)
        else:
            os.environ[RANGES_ENV] = before


def success_at(
    task: str, checkpoint: Path, difficulty: str, scale: float, episodes: int, envs: int, scratch: Path
) -> float:
    """BC's success (%) on `episodes` calibration starts of `difficulty` with its ranges scaled by `scale`."""
    from vrdagger.policy.checkpoint import load_policy
    from vrdagger.policy.evaluation import EvaluationOptions, evaluate

    with sampling_from(scratch, {task: {difficulty: scale}}):
        options = EvaluationOptions(task, episodes, (difficulty,), CALIBRATION_SEED, min(envs, episodes), nthread=1)
        result = evaluate(load_policy(checkpoint), options)
    return 100.0 * result.results[difficulty].success_rate


def calibrate_difficulty(
    measure: Callable[[float], float], target: float, settings: Calibration, tolerance: float = CALIBRATION_TOLERANCE
) -> dict:
    """Bisection on log(scale) from 1 (the shipped range) until a trial lands within `settings.aim` of the target;
    every trial is kept, the closest one is chosen, and `met` says whether it is within `tolerance`. The search
    stops early (`stopped`) where a step the wrong way came back: success that did not fall as the ranges widened
    (or rise as they narrowed) says the ranges are not what sets it, as when BC trains on the wider ranges too."""
    lo, hi, scale = math.log(settings.scale_lo), math.log(settings.scale_hi), 1.0
    trials: list[dict] = []
    stopped = None
    for _ in range(settings.max_trials):
        success = measure(scale)
        trials.append({"scale": scale, "success": success})
        if abs(success - target) <= min(settings.aim, tolerance):
            break
        if len(trials) > 1 and (trials[-2]["success"] - success) * (scale - trials[-2]["scale"]) < 0:
            stopped = (
                f"success went from {trials[-2]['success']:.1f} % to {success:.1f} % as the scale went from "
                f"{trials[-2]['scale']:.3f} to {scale:.3f}: not the way bisection needs"
            )
            break
        if success > target:
            lo = math.log(scale)  # too easy: widen
        else:
            hi = math.log(scale)  # too hard: narrow
        scale = math.exp((lo + hi) / 2)
    best = min(trials, key=lambda t: abs(t["success"] - target))
    met = abs(best["success"] - target) <= tolerance
    return {**best, "target": target, "met": met, "trials": trials, "stopped": stopped}
