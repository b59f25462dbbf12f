"""The actor's side of the Redis bus against a real Redis: wait precision and the STOP hand-over."""

from __future__ import annotations

import statistics
import time
import uuid

import redis

from vrdagger.live.envelope import KIND_BINARY, envelope, stop_message
from vrdagger.live.redis_bus import RedisActorEndpoint, inbox_key


def test_receive_waits_as_long_as_asked_not_one_redis_cron_period(redis_url):
    """The runner waits for the next tick with receive(timeout). A plain BLPOP with a 15 ms timeout returns after
    ~100 ms on an idle Redis (timeouts are checked 10 times a second), which made the control loop drop ticks."""
    endpoint = RedisActorEndpoint(redis_url, f"wait-{uuid.uuid4().hex[:8]}")
    try:
        waits = []
        for _ in range(7):
            start = time.monotonic()
            assert endpoint.receive(0.015) == []
            waits.append(time.monotonic() - start)
        assert 0.012 <= statistics.median(waits) < 0.05, waits
    finally:
        endpoint.close()


def test_messages_arrive_promptly_and_in_order(redis_url):
    session = f"order-{uuid.uuid4().hex[:8]}"
    endpoint = RedisActorEndpoint(redis_url, session)
    client = redis.Redis.from_url(redis_url)
    try:
        sent = [envelope(KIND_BINARY, bytes([i])) for i in range(5)]
        client.rpush(inbox_key(session), *sent)
        got: list[bytes] = []
        deadline = time.monotonic() + 5
        while len(got) < len(sent) and time.monotonic() < deadline:
            got += endpoint.receive(0.05)
        assert got == sent
    finally:
        endpoint.close()
        client.close()


def test_messages_after_stop_stay_for_the_next_actor(redis_url):
    """STOP ends this actor; a message queued behind it (a reconnecting socket's HELLO) is the next actor's."""
    session = f"stop-{uuid.uuid4().hex[:8]}"
    inbox = inbox_key(session)
    client = redis.Redis.from_url(redis_url)
    hello_for_next = envelope(b"H")
    client.rpush(inbox, envelope(KIND_BINARY, b"x"), stop_message(), hello_for_next)
    endpoint = RedisActorEndpoint(redis_url, session)
    try:
        got: list[bytes] = []
        deadline = time.monotonic() + 5
        while stop_message() not in got and time.monotonic() < deadline:
            got += endpoint.receive(0.05)
        assert got == [envelope(KIND_BINARY, b"x"), stop_message()]
        endpoint.stop_reading()
        assert client.lrange(inbox, 0, -1) == [hello_for_next]
        successor = RedisActorEndpoint(redis_url, session)
        try:
            assert successor.receive(2.0) == [hello_for_next]
        finally:
            successor.close()
    finally:
        endpoint.close()
        client.delete(inbox)
        client.close()
