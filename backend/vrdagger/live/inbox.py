"""The messages waiting for an actor: bounded, drained all at once with a timed wait.

Both buses deliver into one (the in-process bus directly, the Redis endpoint from its reader thread), and the
runner waits on it until the next tick. It keeps the newest `maxlen` messages: hand frames are coalesced by the
actor anyway, and nothing may grow without bound behind a stalled actor.
"""

from __future__ import annotations

import threading
from collections import deque


class Inbox:
    def __init__(self, maxlen: int = 256):
        self._messages: deque[bytes] = deque(maxlen=maxlen)
        self._cond = threading.Condition()
        self.dropped = 0

    def put(self, messages: list[bytes]) -> None:
        with self._cond:
            for message in messages:
                if len(self._messages) == self._messages.maxlen:
                    self.dropped += 1
                self._messages.append(message)
            self._cond.notify()

    def take_all(self, timeout: float) -> list[bytes]:
        with self._cond:
            if not self._messages and timeout > 0:
                self._cond.wait(timeout)
            out = list(self._messages)
            self._messages.clear()
        return out
