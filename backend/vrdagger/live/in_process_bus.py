"""The embedded bus: the socket side and the actor in one process (no REDIS_URL).

socket side                                  actor side (`ActorRunner` thread)
send(envelope) ------- Inbox (bounded) ----> receive(timeout) -> actor.on_envelope / actor.tick
on_frame(frame, droppable) <--- callbacks -- publish(frames)
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from vrdagger.live.inbox import Inbox

FrameCallback = Callable[[bytes, bool], None]  # (frame, droppable)


class InProcessBus:
    def __init__(self, max_inbox: int = 256):
        self._inbox = Inbox(max_inbox)
        self._subscribers: set[FrameCallback] = set()
        self._lock = threading.Lock()

    @property
    def dropped(self) -> int:
        return self._inbox.dropped

    # socket side
    def send(self, message: bytes) -> None:
        self._inbox.put([message])

    def subscribe(self, callback: FrameCallback) -> None:
        with self._lock:
            self._subscribers.add(callback)

    def unsubscribe(self, callback: FrameCallback) -> None:
        with self._lock:
            self._subscribers.discard(callback)

    # actor side
    def receive(self, timeout: float) -> list[bytes]:
        return self._inbox.take_all(timeout)

    def publish(self, out: list[tuple[bytes, bool]]) -> None:
        with self._lock:
            subscribers = list(self._subscribers)
        for frame, droppable in out:
            for callback in subscribers:
                callback(frame, droppable)
