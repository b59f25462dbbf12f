"""Transports between a live session actor and the websocket(s) of its session.

    socket side                                  actor side (`ActorRunner`, a thread or a Celery task)
    send(envelope) ------- inbox (bounded) ----> receive(timeout) -> actor.on_envelope / actor.tick
    on_frame(frame, droppable) <--- outbox ----- publish(frames)

* `InProcessBus`: a bounded deque with a condition variable in, callbacks out (embedded default).
* Redis (`RedisSocketSide` / `RedisActorEndpoint`): a Redis list per session in (RPUSH + LTRIM: bounded), a
  pub/sub channel per session out (first byte: droppable flag). The actor runs on a Celery worker (`live` queue)
  and may sit on another machine. A reader thread drains the list with BLPOP into an `Inbox` and the runner waits
  on that: Redis checks blocking timeouts only `hz` times a second (10 by default), so a BLPOP asked to wait 15 ms
  for the next tick waits 100 ms when no message comes, and the control loop would fall behind.

Nothing grows without bound: the inbox keeps the newest `max_inbox` messages (hand frames are coalesced by the
actor anyway), the socket's `Outbox` keeps at most two droppable frames.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable

from vrdagger.live.actor import KIND_STOP, LiveSessionActor, envelope

log = logging.getLogger(__name__)

FrameCallback = Callable[[bytes, bool], None]


class Inbox:
    """The messages for an actor: bounded (the newest `maxlen` are kept), drained all at once with a timed wait."""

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


def _keys(session_id: str) -> tuple[str, str]:
    return f"vrdagger:live:{session_id}:in", f"vrdagger:live:{session_id}:out"


def _alive_key(session_id: str) -> str:
    return f"vrdagger:live:{session_id}:alive"


class RedisActorEndpoint:
    """The actor's side of the Redis bus: a reader thread moves the session's list into an `Inbox`."""

    READ_BLOCK_S = 0.25  # the reader's BLPOP timeout: how long `close` waits for it (to ~0.35 s at hz 10)

    def __init__(self, redis_url: str, session_id: str, max_inbox: int = 256):
        import redis

        self.client = redis.Redis.from_url(redis_url)  # a connection pool: the reader blocks on its own connection
        self.inbox, self.channel = _keys(session_id)
        self.alive_key = _alive_key(session_id)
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
            if batch[stop + 1:]:
                self.client.lpush(self.inbox, *reversed(batch[stop + 1:]))
            self._local.put(batch[:stop + 1])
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
        self.inbox, self.channel = _keys(session_id)
        self.alive_key = _alive_key(session_id)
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


class ActorRunner:
    """Runs an actor on an endpoint: answers messages as they come, ticks at the control rate.

    Ticks are scheduled on an absolute grid (period 1 / rate); a late tick runs at once, and a runner more than
    `max_lag_ticks` behind drops the backlog rather than racing (sim time then lags wall time, which the
    teleop benchmark measures). `idle_timeout_s` ends the run when no message arrived for that long.
    """

    def __init__(self, actor: LiveSessionActor, endpoint, idle_timeout_s: float | None = None,
                 max_lag_ticks: int = 3, heartbeat: Callable[[], None] | None = None):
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
        return {**self.actor.stats(), "wall_s": wall, "sim_s": sim,
                "realtime_ratio": sim / wall if wall > 0 else None, "late_ticks": self.late_ticks,
                "dropped_ticks": self.dropped_ticks,
                "tick_failures": self.tick_failures}

    def start_thread(self) -> threading.Thread:
        thread = threading.Thread(target=self.run, name=f"live-{self.actor.session_id}", daemon=True)
        thread.start()
        return thread

    def stop(self) -> None:
        self.stop_event.set()


def stop_message() -> bytes:
    return envelope(KIND_STOP)


def stop_remote(redis_url: str, session_id: str) -> None:
    """Ask the actor of `session_id` on whatever worker runs it to stop (synchronous; tools and benchmarks)."""
    import redis

    with redis.Redis.from_url(redis_url) as client:
        client.rpush(_keys(session_id)[0], stop_message())
