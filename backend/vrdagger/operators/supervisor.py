"""The simulated supervisor: the people's stand-in that reviews failed rollouts (the rule, with noise, below).

A person reviewing a failed rollout sees the policy's motion against the task's progress: the valve turning,
the drawer opening, the pan lifted and carried. What makes them intervene is the moment progress stops or goes
back while the episode is not yet done. The supervisor reads that from a per-step progress signal the caller
computes from the rollout's recorded states, in units of the task's goal (0 at the start, 1 when the goal
holds: e.g. the valve's rotation / (pi/2), the target drawer's opening / 0.15 m, the pan's reach-lift-place
stage). Fold the approach into it (e.g. 0.3 x how far the hand has closed on the handle) so that a purposeful
reach does not read as a stall.

Rule. A window [start, stop) stalls when progress gains less than `min_gain` (default 0.05 of the goal) from
its first to its last step while the goal is not reached at its start (regress: the gain is negative).

- Snippets (Corrective): the supervisor picks the earliest stalled window (the first place the policy gets
  stuck, which later stalls follow from); none stalls -> rejects all.
- Whole rollout (HIL): the supervisor scrubs to the stall's onset, the first step from which the next
  `window_steps` stall, misjudged by Gaussian noise of `scrub_sigma_s` (default 0.25 s, an assumption: five
  steps at 20 Hz) and clipped to the rollout; no stall -> rejects.
- Lapses: with probability `lapse_p` (default 0.05) the supervisor is inattentive and picks uniformly: a random
  snippet, or a random step. 0.05 lies in the range of lapse rates psychophysics fits to people (0 to 0.06:
  Wichmann, F. A., Hill, N. J. (2001), The psychometric function: I, Percept. Psychophys. 63(8), 1293-1313).

Everything random comes from the numpy Generator the supervisor is built with: the same seed, the same choices.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

MIN_GAIN = 0.05
LAPSE_P = 0.05
SCRUB_SIGMA_S = 0.25
GOAL = 1.0  # progress at which the task's goal holds


@dataclass(frozen=True)
class SnippetChoice:
    """The index of the picked window in the list shown (None: rejected all) and why."""

    index: int | None
    reason: str  # "stall", "lapse" or "no_stall"


@dataclass(frozen=True)
class ScrubChoice:
    """The rollout step scrubbed to (None: rejected) and why."""

    step: int | None
    reason: str  # "stall", "lapse" or "no_stall"


def _progress(progress: np.ndarray) -> np.ndarray:
    progress = np.asarray(progress, dtype=np.float64)
    if progress.ndim != 1 or len(progress) == 0:
        raise ValueError(f"progress is one value per step (T,), T >= 1; got shape {progress.shape}")
    if not np.all(np.isfinite(progress)):
        raise ValueError("progress has non-finite values")
    return progress


def window_stalls(progress: np.ndarray, start: int, stop: int, min_gain: float = MIN_GAIN) -> bool:
    """Whether progress over steps [start, stop) gains less than `min_gain` while the goal is not reached."""
    if not 0 <= start < stop <= len(progress):
        raise ValueError(f"window [{start}, {stop}) lies outside the rollout's steps [0, {len(progress)})")
    return bool(progress[start] < GOAL and progress[stop - 1] - progress[start] < min_gain)


def stall_onset(progress: np.ndarray, window_steps: int, min_gain: float = MIN_GAIN) -> int | None:
    """The first step from which the next `window_steps` steps stall (None: the rollout never stalls)."""
    progress = _progress(progress)
    if window_steps < 1:
        raise ValueError(f"window_steps must be at least 1, got {window_steps}")
    width = min(window_steps, len(progress))
    first, last = progress[:len(progress) - width + 1], progress[width - 1:]  # every window's ends
    stalled = np.flatnonzero((first < GOAL) & (last - first < min_gain))
    return int(stalled[0]) if len(stalled) else None


class SimulatedSupervisor:
    def __init__(self, rng: np.random.Generator, min_gain: float = MIN_GAIN, lapse_p: float = LAPSE_P,
                 scrub_sigma_s: float = SCRUB_SIGMA_S):
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
        if not 0 <= lapse_p <= 1:
            raise ValueError(f"lapse_p is a probability in [0, 1], got {lapse_p!r}")
        if not scrub_sigma_s >= 0:
            raise ValueError(f"scrub_sigma_s must be non-negative, got {scrub_sigma_s!r}")
        if not np.isfinite(min_gain):
            raise ValueError(f"min_gain must be finite, got {min_gain!r}")
        self.rng, self.min_gain, self.lapse_p, self.scrub_sigma_s = rng, min_gain, lapse_p, scrub_sigma_s

    def _lapses(self) -> bool:
        return bool(self.rng.random() < self.lapse_p)

    def choose_snippet(self, progress: np.ndarray, windows: Sequence[tuple[int, int]]) -> SnippetChoice:
        """Pick one of the `windows` ([start, stop) step spans of the rollout, as shown) or reject all."""
        progress = _progress(progress)
        if not windows:
            raise ValueError("there is no snippet to choose from")
        stalled = [i for i, (start, stop) in enumerate(windows)
                   if window_stalls(progress, int(start), int(stop), self.min_gain)]
        if self._lapses():
            return SnippetChoice(int(self.rng.integers(len(windows))), "lapse")
        if not stalled:
            return SnippetChoice(None, "no_stall")
        return SnippetChoice(min(stalled, key=lambda i: (windows[i][0], i)), "stall")

    def choose_step(self, progress: np.ndarray, window_steps: int, control_hz: float) -> ScrubChoice:
        """Scrub a whole rollout to the step to take over from (HIL inspection), or reject it."""
        progress = _progress(progress)
        if not control_hz > 0:
            raise ValueError(f"control_hz must be positive, got {control_hz!r}")
        onset = stall_onset(progress, window_steps, self.min_gain)
        last = len(progress) - 1
        if self._lapses():
            return ScrubChoice(int(self.rng.integers(len(progress))), "lapse")
        if onset is None:
            return ScrubChoice(None, "no_stall")
        misjudged = onset + self.rng.normal(0.0, self.scrub_sigma_s) * control_hz
        return ScrubChoice(int(np.clip(round(misjudged), 0, last)), "stall")
