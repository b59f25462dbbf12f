"""Per-connection outgoing queue: state frames are latest-wins, control frames are never dropped.

A slow client must not make the server buffer without bound, and it must not lose an ERROR or PONG either.
Droppable frames are kept per frame type (POSES, STATE): at most `max_state_frames` of each.
"""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import Callable


class Outbox:
    def __init__(self, max_state_frames: int = 2, max_control_frames: int = 1024):
        self._frames: deque[tuple[bytes, bool]] = deque()
        self._ready = asyncio.Event()
        self._max_state = max_state_frames
        self._max_control = max_control_frames
        self.dropped = 0
        self.greeted = False
        self._closed = False
        self.unsubscribe: Callable[[], object] | None = None  # its result, if any, is ignored

    def push(self, frame: bytes, droppable: bool = False) -> None:
        self._frames.append((frame, droppable))
        if droppable:
            kind = frame[3:4]
            state = [item for item in self._frames if item[1] and item[0][3:4] == kind]
            while len(state) > self._max_state:  # drop the oldest state frames of this type first
                oldest = state.pop(0)
                self._frames.remove(oldest)
                self.dropped += 1
        elif len(self._frames) > self._max_control + 2 * self._max_state:
            self._frames.popleft()  # a client that never reads: bounded even for control frames
            self.dropped += 1
        self._ready.set()

    def close(self) -> None:
        """No frames after the queued ones: `get` returns None once they are sent (the socket then closes)."""
        self._closed = True
        self._ready.set()

    async def get(self) -> bytes | None:
        while not self._frames:
            if self._closed:
                return None
            self._ready.clear()
            await self._ready.wait()
        frame, _ = self._frames.popleft()
        return frame
