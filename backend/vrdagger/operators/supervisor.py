"""The simulated supervisor: the people's stand-in that reviews failed rollouts (the rule, with noise, below).

A person reviewing a failed rollout sees the policy's motion against the task's progress: the valve turning,
the drawer opening, the pan lifted and carried. What makes them intervene is the moment progress stops or goes
back while the episode is not yet done. The supervisor reads that from a per-step progress signal the caller
computes from the rollout's recorded states, in units of the task's goal (0 at the start, 1 when the goal
holds: e.g. the valve's rotation / (pi/2), the target drawer's opening / 0.15 m, the pan's reach-lift-place
stage). Fold the approach into it (e.g. 0.3 x how far the hand has closed on the handle) so that a purposeful
reach does not read as a stall.

Rule. Progress stalls over a stretch of `stall_s` (default 1 s, half a snippet: a freeze a person notices)
when it gains less than `min_gain` (default 0.05 of the goal, a quarter of the 0.2 / s of a task done in 5 s)
while the goal is not reached at the stretch's start; going back is a negative gain, so it stalls too.

- Snippets (Corrective): a window shows a stall when a stalled stretch lies inside it (the whole window when
  it is shorter). The supervisor picks the earliest such window (the first place the policy gets stuck, which
  later stalls follow from); none shows a stall -> rejects all.
- Whole rollout (HIL): the supervisor scrubs to the stall's onset, the first step whose stretch stalls,
  misjudged by Gaussian noise of `scrub_sigma_s` (default 0.25 s, an assumption: five steps at 20 Hz) and
  clipped to the rollout; no stall -> rejects.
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
STALL_S = 1.0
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


def _stretch_steps(stall_s: float, control_hz: float) -> int:
    if not control_hz > 0 or not np.isfinite(control_hz):
        raise ValueError(f"control_hz must be a positive number, got {control_hz!r}")
    return max(1, int(round(stall_s * control_hz)))


def stalled_starts(progress: np.ndarray, stretch_steps: int, min_gain: float = MIN_GAIN) -> np.ndarray:
    """Per step t: whether progress over [t, t + stretch_steps) stalls (only t whose stretch fits)."""
    progress = _progress(progress)
    if stretch_steps < 1:
        raise ValueError(f"stretch_steps must be at least 1, got {stretch_steps}")
    width = min(stretch_steps, len(progress))
    first, last = progress[: len(progress) - width + 1], progress[width - 1 :]  # every stretch's ends
    return (first < GOAL) & (last - first < min_gain)


def window_stalls(progress: np.ndarray, start: int, stop: int, stretch_steps: int, min_gain: float = MIN_GAIN) -> bool:
    """Whether a stalled stretch lies inside steps [start, stop) (the whole window if it is shorter)."""
    progress = _progress(progress)
    if not 0 <= start < stop <= len(progress):
        raise ValueError(f"window [{start}, {stop}) lies outside the rollout's steps [0, {len(progress)})")
    return bool(stalled_starts(progress[start:stop], stretch_steps, min_gain).any())


def stall_onset(progress: np.ndarray, stretch_steps: int, min_gain: float = MIN_GAIN) -> int | None:
    """The first step whose stretch stalls (None: the rollout never stalls)."""
    stalled = np.flatnonzero(stalled_starts(progress, stretch_steps, min_gain))
    return int(stalled[0]) if len(stalled) else None


class SimulatedSupervisor:
    def __init__(
        self,
        rng: np.random.Generator,
        min_gain: float = MIN_GAIN,
        stall_s: float = STALL_S,
        lapse_p: float = LAPSE_P,
        scrub_sigma_s: float = SCRUB_SIGMA_S,
    ):
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
        if not 0 <= lapse_p <= 1:
            raise ValueError(f"lapse_p is a probability in [0, 1], got {lapse_p!r}")
        if not scrub_sigma_s >= 0:
            raise ValueError(f"scrub_sigma_s must be non-negative, got {scrub_sigma_s!r}")
        if not np.isfinite(min_gain):
            raise ValueError(f"min_gain must be finite, got {min_gain!r}")
        if not stall_s > 0:
            raise ValueError(f"stall_s must be positive, got {stall_s!r}")
        self.rng, self.min_gain, self.stall_s = rng, min_gain, stall_s
        self.lapse_p, self.scrub_sigma_s = lapse_p, scrub_sigma_s

    def _lapses(self) -> bool:
        return bool(self.rng.random() < self.lapse_p)

    def choose_snippet(
        self, progress: np.ndarray, windows: Sequence[tuple[int, int]], control_hz: float
    ) -> SnippetChoice:
        """Pick one of the `windows` ([start, stop) step spans of the rollout, as shown) or reject all."""
        progress = _progress(progress)
        if not windows:
            raise ValueError("there is no snippet to choose from")
        stretch = _stretch_steps(self.stall_s, control_hz)
        stalled = [
            i
            for i, (start, stop) in enumerate(windows)
            if window_stalls(progress, int(start), int(stop), stretch, self.min_gain)
        ]
        if self._lapses():
            return SnippetChoice(int(self.rng.integers(len(windows))), "lapse")
        if not stalled:
            return SnippetChoice(None, "no_stall")
        return SnippetChoice(min(stalled, key=lambda i: (windows[i][0], i)), "stall")

    def choose_step(self, progress: np.ndarray, control_hz: float) -> ScrubChoice:
        """Scrub a whole rollout to the step to take over from (HIL inspection), or reject it."""
        progress = _progress(progress)
        onset = stall_onset(progress, _stretch_steps(self.stall_s, control_hz), self.min_gain)
        last = len(progress) - 1
        if self._lapses():
            return ScrubChoice(int(self.rng.integers(len(progress))), "lapse")
        if onset is None:
            return ScrubChoice(None, "no_stall")
        misjudged = onset + self.rng.normal(0.0, self.scrub_sigma_s) * control_hz
        return ScrubChoice(int(np.clip(round(misjudged), 0, last)), "stall")
