"""teleop: the operator drives, recorded as a demonstration.

Each episode starts with the robot holding its initial pose until the operator's hand is aligned with it
(`align_to_start`; the robot would otherwise jump to wherever the hand is); then the operator drives. Recording
is armed from the start (`auto_record`, or RECORD) and gated by alignment: one "human" / "demonstration" segment.
"""

from __future__ import annotations

from vrdagger.live.controllers.base import ModeController
from vrdagger.protocol.frames import Phase


class TeleopController(ModeController):
    episode_kind = "demo"

    def start_episode(self) -> Phase:
        super().start_episode()
        return Phase.ALIGNING if self.config.align_to_start else Phase.ACTIVE
