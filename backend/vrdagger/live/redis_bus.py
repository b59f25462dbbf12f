"""The deployed bus: the actor on a Celery worker (`live` queue), the socket on any backend replica, Redis between.

    socket side (`RedisSocketSide`, asyncio)      actor side (`RedisActorEndpoint`, on the worker)
    send: RPUSH + LTRIM -- list <id>:in -------> reader thread: BLPOP -> Inbox -> receive(timeout)
    frames(callback) <---- channel <id>:out ---- publish: PUBLISH (first byte: droppable flag)
    claim / alive ---------- key <id>:alive ---- heartbeat (3 s TTL) / clear

The runner never waits on Redis for its tick: Redis checks blocking timeouts only `hz` times a second (10 by
default), so a BLPOP asked to wait 15 ms for the next tick waits 100 ms when no message comes, and the control
loop would fall behind. A reader thread drains the list into an `Inbox` instead, and the runner waits on that.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

from vrdagger.live.envelope import KIND_STOP, stop_message
from vrdagger.live.in_process_bus import FrameCallback
from vrdagger.live.inbox import Inbox

log = logging.getLogger(__name__)


def inbox_key(session_id: str) -> str:
    return f"vrdagger:live:{session_id}:in"


def channel_key(session_id: str) -> str:
    return f"vrdagger:live:{session_id}:out"


def alive_key(session_id: str) -> str:
    return f"vrdagger:live:{session_id}:alive"


class RedisActorEndpoint:
    """The actor's side of the Redis bus: a reader thread moves the session's list into an `Inbox`."""

    READ_BLOCK_S = 0.25  # the reader's BLPOP timeout: how long `close` waits for it (to ~0.35 s at hz 10)

    def __init__(self, redis_url: str, session_id: str, max_inbox: int = 256):
        import redis

        self.client = redis.Redis.from_url(redis_url)  # a connection pool: the reader blocks on its own connection
        self.inbox, self.channel = inbox_key(session_id), channel_key(session_id)
        self.alive_key = alive_key(session_id)
        self.max_inbox = max_inbox
        self._local = Inbox(max_inbox)
        self._closed = threading.Event()
        self._reader = threading.Thread(target=self._read, name=f"live-inbox-{session_id}", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        import redis

        while not self._closed.is_set():
            try:
                item = self.client.blpop([self.inbox], timeout=self.READ_BLOCK_S)
                if item is None:
                    continue
                rest = self.client.lpop(self.inbox, self.max_inbox)
            except redis.RedisError:
                if self._closed.is_set():
                    return
                log.exception("live inbox %s: Redis read failed; retrying", self.inbox)
                self._closed.wait(0.1)
                continue
            batch = [item[1], *(rest or ())]
            stop = next((i for i, message in enumerate(batch) if message[:1] == KIND_STOP), None)
            if stop is None:
                self._local.put(batch)
                continue
            # STOP is this actor's last message: what follows is for the session's next actor, so it goes back
            if batch[stop + 1 :]:
                self.client.lpush(self.inbox, *reversed(batch[stop + 1 :]))
            self._local.put(batch[: stop + 1])
            return

    def stop_reading(self) -> None:
        """Leave the session's list to whoever comes next (an actor that ended without STOP: idle timeout)."""
        self._closed.set()
        self._reader.join(self.READ_BLOCK_S + 0.5)  # Redis may round the BLPOP timeout up to 1 / hz

    def receive(self, timeout: float) -> list[bytes]:
        return self._local.take_all(timeout)

    def publish(self, out: list[tuple[bytes, bool]]) -> None:
        if not out:
            return
        pipe = self.client.pipeline(transaction=False)
        for frame, droppable in out:
            pipe.publish(self.channel, (b"\x01" if droppable else b"\x00") + frame)
        pipe.execute()

    def heartbeat(self, ttl_s: float = 3.0) -> None:
        self.client.set(self.alive_key, b"1", px=int(ttl_s * 1000))

    def clear(self) -> None:
        self.client.delete(self.alive_key)

    def close(self) -> None:
        self.stop_reading()
        self.client.close()


class RedisSocketSide:
    """The websocket's side of the Redis bus (asyncio)."""

    def __init__(self, redis_url: str, session_id: str, max_inbox: int = 256):
        import redis.asyncio as aioredis

        self.client = aioredis.Redis.from_url(redis_url)
        self.inbox, self.channel = inbox_key(session_id), channel_key(session_id)
        self.alive_key = alive_key(session_id)
        self.max_inbox = max_inbox

    async def send(self, message: bytes) -> None:
        pipe = self.client.pipeline(transaction=False)
        pipe.rpush(self.inbox, message)
        pipe.ltrim(self.inbox, -self.max_inbox, -1)
        await pipe.execute()

    async def alive(self) -> bool:
        return bool(await self.client.exists(self.alive_key))

    async def claim(self, ttl_s: float = 30.0) -> bool:
        """Atomically mark the session as starting; False if an actor runs (or is starting) already.

        The actor's heartbeat takes the key over; a task no worker picks up releases it after `ttl_s`.
        """
        return bool(await self.client.set(self.alive_key, b"starting", nx=True, px=int(ttl_s * 1000)))

    async def frames(self, callback: FrameCallback, subscribed: Callable[[], None] | None = None) -> None:
        """Deliver published frames to `callback` until cancelled."""
        pubsub = self.client.pubsub()
        await pubsub.subscribe(self.channel)
        if subscribed is not None:
            subscribed()
        try:
            async for message in pubsub.listen():
                if message.get("type") == "message":
                    data = message["data"]
                    callback(data[1:], data[:1] == b"\x01")
        finally:
            await pubsub.unsubscribe(self.channel)
            await pubsub.aclose()

    async def close(self) -> None:
        await self.client.aclose()


def stop_remote(redis_url: str, session_id: str) -> None:
    """Ask the actor of `session_id` on whatever worker runs it to stop (synchronous; tools and benchmarks)."""
    import redis

    with redis.Redis.from_url(redis_url) as client:
        client.rpush(inbox_key(session_id), stop_message())
