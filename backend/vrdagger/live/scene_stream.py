"""A plain scene streamed to the page (`LiveConfig.task=None`): its bodies move (the scene's scripted motion, if
any), nobody drives and nothing is recorded. Hand frames are taken and counted like an actor's, commands ignored.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from vrdagger.live.config import LiveConfig
from vrdagger.live.stream import Frames, LiveStream
from vrdagger.protocol import frames


class SceneStream(LiveStream):
    def __init__(self, session_id: str, config: LiveConfig, clock: Callable[[], float] = time.monotonic):
        if config.scene_id is None:
            raise ValueError("a scene stream needs a scene_id")
        super().__init__(session_id, config, clock)
        from vrdagger.sim.glb_export import body_names
        from vrdagger.sim.scene_stepper import SceneStepper

        self.stepper = SceneStepper(config.scene_id)
        self.model = self.stepper.model
        self.scene_id = config.scene_id
        self.bodies = body_names(self.model)

    @property
    def sim_time(self) -> float:
        return self.stepper.time

    def tick(self, now: float | None = None) -> Frames:
        start = time.perf_counter()
        self.metrics.ticks += 1
        stepper = self.stepper
        stepper.advance_to(stepper.time + 1.0 / self.rate_hz)
        out = [(frames.encode_poses(self.next_seq(frames.FrameType.POSES), stepper.time, stepper.body_poses()), True)]
        self.metrics.tick_seconds.append(time.perf_counter() - start)
        return out
