"""takeover: the operator corrects a recorded episode from one of its states.

The simulator is restored to the recorded state (`takeover_state`) and holds there, clock stopped (the robot
hand is the "ghost"), until the operator's hand is aligned with it; then the operator drives, and the correction
is recorded to the end of the episode (success or time limit) as a "correction" of its parent episode.
Corrective review and HIL takeovers are takeovers too: they subclass this one.
"""

from __future__ import annotations

import numpy as np

from vrdagger.live.controllers.base import ModeController
from vrdagger.protocol.frames import Phase


class TakeoverController(ModeController):
    episode_kind = "correction"
    stops_clock_while_aligning = True  # the correction starts from the recorded state exactly

    def start_episode(self) -> Phase:
        from vrdagger.sim.state import SimState

        super().start_episode()
        self.env.set_state(SimState(np.asarray(self.config.takeover_state, dtype=np.float64), self.env.signature))
        return Phase.ALIGNING

    def arms_recording(self) -> bool:
        return self.config.record  # a takeover is there to be recorded

    def first_segment(self, actor: str) -> tuple[str, int | None]:
        return "correction", 0
