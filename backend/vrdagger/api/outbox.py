"""Per-connection outgoing queue: state frames are latest-wins, control frames are never dropped.

A slow client must not make the server buffer without bound, and it must not lose an ERROR or PONG either.
"""

from __future__ import annotations

import asyncio
from collections import deque


class Outbox:
    def __init__(self, max_state_frames: int = 2):
        self._frames: deque[tuple[bytes, bool]] = deque()
        self._ready = asyncio.Event()
        self._max_state = max_state_frames
        self.dropped = 0

    def push(self, frame: bytes, droppable: bool = False) -> None:
        self._frames.append((frame, droppable))
        if droppable:
            state = [item for item in self._frames if item[1]]
            while len(state) > self._max_state:  # drop the oldest state frames first
                oldest = state.pop(0)
                self._frames.remove(oldest)
                self.dropped += 1
        self._ready.set()

    async def get(self) -> bytes:
        while not self._frames:
            self._ready.clear()
            await self._ready.wait()
        frame, _ = self._frames.popleft()
        return frame
