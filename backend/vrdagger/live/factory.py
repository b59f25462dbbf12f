"""The live stream a session gets: a `LiveSessionActor` for a task, a `SceneStream` for a plain scene."""

from __future__ import annotations

import time
from collections.abc import Callable

from vrdagger.live.actor import LiveSessionActor
from vrdagger.live.config import LiveConfig
from vrdagger.live.policy import Policy
from vrdagger.live.recording import RecorderFactory
from vrdagger.live.scene_stream import SceneStream
from vrdagger.live.stream import LiveStream


def open_stream(
    session_id: str,
    config: LiveConfig,
    recorder_factory: RecorderFactory | None = None,
    policy: Policy | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> LiveStream:
    if config.task is None:
        return SceneStream(session_id, config, clock=clock)
    return LiveSessionActor(session_id, config, recorder_factory=recorder_factory, policy=policy, clock=clock)
