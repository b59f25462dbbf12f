"""hil_takeover: HIL inspection's correction. The operator watched the whole failed rollout, scrubbed to the step
where it went wrong and takes over there; the session runs as a takeover, and the episode is a "hil_correction"
(the baseline's data, kept apart from uncertainty-guided corrections)."""

from __future__ import annotations

from vrdagger.live.controllers.takeover import TakeoverController


class HILTakeoverController(TakeoverController):
    episode_kind = "hil_correction"
