from __future__ import annotations

import pytest

from vrdagger.testing.services import flush_redis, redis_server


@pytest.fixture(scope="session")
def redis_url():
    with redis_server() as url:
        yield url


@pytest.fixture
def empty_redis_url(redis_url: str) -> str:
    """The Redis database emptied for this test: what a workflow left queued (its tail, a dead worker's
    unacknowledged task) never reaches the next test's workers."""
    flush_redis(redis_url)
    return redis_url
