"""In-process live sessions: one simulation per session, stepped in real time, fanned out to its sockets.

The session keeps running for a grace period after its last socket closes, so a client that reconnects
continues the same simulation (the headset's Wi-Fi drops; the episode must not).
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections import Counter

from vrdagger.api.outbox import Outbox
from vrdagger.protocol import frames
from vrdagger.sim.glb_export import body_names
from vrdagger.sim.scene_stepper import SceneStepper

log = logging.getLogger(__name__)


class LiveSession:
    def __init__(self, session_id: str, scene_id: str, rate_hz: float = 60.0):
        self.session_id = session_id
        self.scene_id = scene_id
        self.rate_hz = rate_hz
        self.stepper = SceneStepper(scene_id)
        self.bodies = body_names(self.stepper.model)
        self.outboxes: set[Outbox] = set()
        self.errors: Counter[int] = Counter()
        self.latest_hand: frames.HandFrame | None = None  # coalesced: latest wins
        self.hand_frames = 0
        self._seq = Counter()
        self._task: asyncio.Task | None = None

    def next_seq(self, kind: frames.FrameType) -> int:
        self._seq[kind] += 1
        return self._seq[kind] - 1

    def hello(self) -> bytes:
        info = {"protocol": frames.VERSION, "session_id": self.session_id, "scene_id": self.scene_id,
                "bodies": self.bodies, "rate_hz": self.rate_hz}
        return frames.encode_hello(self.next_seq(frames.FrameType.HELLO), self.stepper.time, info)

    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.get_running_loop().create_task(self._run(), name=f"live-{self.session_id}")

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            try:
                await self._task
            except asyncio.CancelledError:
                pass
            self._task = None

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        period = 1.0 / self.rate_hz
        start_wall, start_sim = loop.time(), self.stepper.time
        tick = 0
        while True:
            tick += 1
            target = start_sim + (loop.time() - start_wall)
            await loop.run_in_executor(None, self.stepper.advance_to, target)  # mj_step releases the GIL
            frame = frames.encode_poses(self.next_seq(frames.FrameType.POSES), self.stepper.time,
                                        self.stepper.body_poses())
            for outbox in list(self.outboxes):
                outbox.push(frame, droppable=True)
            await asyncio.sleep(max(0.0, start_wall + tick * period - loop.time()))

    def handle_client_frame(self, data: bytes | str) -> bytes | None:
        """Decode one client message; answer PING with PONG and bad input with an ERROR frame."""
        if isinstance(data, str):
            return self._error(frames.ErrorCode.MALFORMED, "text messages are not part of the protocol")
        try:
            header, hand = frames.decode_client_frame(data)
        except frames.FrameError as error:
            return self._error(error.code, str(error))
        if header.type == frames.FrameType.PING:
            return frames.encode_pong(self.next_seq(frames.FrameType.PONG), self.stepper.time, header.time,
                                      time.time())
        self.latest_hand = hand
        self.hand_frames += 1
        return None

    def _error(self, code: int, message: str) -> bytes:
        self.errors[int(code)] += 1
        return frames.encode_error(self.next_seq(frames.FrameType.ERROR), self.stepper.time, code, message)


class LiveHub:
    """Owns the running sessions of this process."""

    def __init__(self, grace_s: float = 30.0):
        self.sessions: dict[str, LiveSession] = {}
        self.grace_s = grace_s
        self._reapers: dict[str, asyncio.Task] = {}

    def attach(self, session_id: str, scene_id: str) -> tuple[LiveSession, Outbox]:
        reaper = self._reapers.pop(session_id, None)
        if reaper is not None:
            reaper.cancel()
        live = self.sessions.get(session_id)
        if live is None:
            live = self.sessions[session_id] = LiveSession(session_id, scene_id)
            live.start()
        outbox = Outbox()
        live.outboxes.add(outbox)
        return live, outbox

    def detach(self, live: LiveSession, outbox: Outbox) -> None:
        live.outboxes.discard(outbox)
        if not live.outboxes:
            self._reapers[live.session_id] = asyncio.get_running_loop().create_task(self._reap(live))

    async def _reap(self, live: LiveSession) -> None:
        await asyncio.sleep(self.grace_s)
        if not live.outboxes and self.sessions.get(live.session_id) is live:
            del self.sessions[live.session_id]
            await live.stop()
            log.info("live session %s stopped after %.0f s without clients", live.session_id, self.grace_s)

    async def close(self) -> None:
        for reaper in self._reapers.values():
            reaper.cancel()
        for live in list(self.sessions.values()):
            await live.stop()
        self.sessions.clear()
