"""Runs a live stream (a session actor or a plain scene) on a bus endpoint: answers messages as they come and
ticks at the control rate. The same loop runs in a thread of the backend (`InProcessBus`) and in a Celery task
(`RedisActorEndpoint`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from vrdagger.live.envelope import KIND_STOP
from vrdagger.live.stream import LiveStream

log = logging.getLogger(__name__)


class ActorRunner:
    """Ticks are scheduled on an absolute grid (period 1 / rate); a late tick runs at once, and a runner more than
    `max_lag_ticks` behind drops the backlog rather than racing (sim time then lags wall time, which the
    teleop benchmark measures). `idle_timeout_s` ends the run when no message arrived for that long.

    The endpoint: `receive(timeout) -> list[bytes]` (envelopes) and `publish(list[(frame, droppable)])`.
    """

    def __init__(
        self,
        actor: LiveStream,
        endpoint,
        idle_timeout_s: float | None = None,
        max_lag_ticks: int = 3,
        heartbeat: Callable[[], None] | None = None,
    ):
        self.actor, self.endpoint = actor, endpoint
        self.idle_timeout_s = idle_timeout_s
        self.max_lag_ticks = max_lag_ticks
        self.heartbeat = heartbeat
        self.stop_event = threading.Event()
        self.started_wall: float | None = None
        self.started_sim: float | None = None
        self.late_ticks = 0
        self.dropped_ticks = 0
        self.tick_failures = 0

    def run(self) -> dict:
        actor, endpoint = self.actor, self.endpoint
        period = 1.0 / actor.rate_hz
        clock = time.monotonic
        start = clock()
        self.started_wall, self.started_sim = start, actor.sim_time
        next_tick = start
        last_message = start
        last_beat = 0.0
        while not self.stop_event.is_set():
            now = clock()
            messages = endpoint.receive(max(0.0, next_tick - now))
            now = clock()
            for message in messages:
                if message[:1] == KIND_STOP:
                    self.stop_event.set()
                    break
                try:
                    endpoint.publish(actor.on_envelope(message, now))
                except Exception:  # noqa: BLE001 - one bad message must not end the session
                    log.exception("live session %s: message handling failed", actor.session_id)
            if messages:
                last_message = now
            if self.idle_timeout_s is not None and now - last_message > self.idle_timeout_s:
                log.info("live session %s idle for %.0f s: stopping", actor.session_id, self.idle_timeout_s)
                break
            if self.heartbeat is not None and now - last_beat > 1.0:
                self.heartbeat()
                last_beat = now
            if now >= next_tick:
                if now - next_tick > self.max_lag_ticks * period:
                    skipped = int((now - next_tick) / period)
                    self.dropped_ticks += skipped
                    next_tick += skipped * period
                elif now - next_tick > 0.5 * period:
                    self.late_ticks += 1
                try:
                    endpoint.publish(actor.tick())
                except Exception:  # noqa: BLE001 - keep the session alive; the failure is logged
                    self.tick_failures += 1
                    log.exception("live session %s: control step failed", actor.session_id)
                next_tick += period
        return self.summary()

    def summary(self) -> dict:
        wall = time.monotonic() - (self.started_wall or time.monotonic())
        sim = self.actor.sim_time - (self.started_sim or 0.0)
        return {
            **self.actor.stats(),
            "wall_s": wall,
            "sim_s": sim,
            "realtime_ratio": sim / wall if wall > 0 else None,
            "late_ticks": self.late_ticks,
            "dropped_ticks": self.dropped_ticks,
            "tick_failures": self.tick_failures,
        }

    def start_thread(self) -> threading.Thread:
        thread = threading.Thread(target=self.run, name=f"live-{self.actor.session_id}", daemon=True)
        thread.start()
        return thread

    def stop(self) -> None:
        self.stop_event.set()
