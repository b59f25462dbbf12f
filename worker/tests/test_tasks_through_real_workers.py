"""A Celery task through a real worker: once on the embedded SQLite broker, once through Redis."""

from __future__ import annotations

from pathlib import Path

import pytest
from celery.contrib.testing.worker import start_worker

from vrdagger.settings import Settings
from vrdagger_worker.app import make_celery


def _run_scene_summary(app) -> dict:
    with start_worker(app, pool="threads", concurrency=1, perform_ping_check=False, shutdown_timeout=20):
        result = app.send_task("vrdagger.scenes.summary", args=["tabletop"], queue="default")
        return result.get(timeout=60)


def test_embedded_sqlite_broker(tmp_path: Path):
    settings = Settings(data_dir=tmp_path / "var" / "data")
    app = make_celery(settings)
    assert app.conf.broker_url.startswith("sqla+sqlite:///")
    summary = _run_scene_summary(app)
    assert "hand" in summary["bodies"] and summary["nq"] > 0 and summary["glb_bytes"] > 1000
    assert (tmp_path / "var" / "celery-broker.db").exists()  # durable: the queue is a file, not memory


def test_redis_broker(tmp_path: Path, redis_url: str):
    settings = Settings(data_dir=tmp_path / "var" / "data", redis_url=redis_url)
    app = make_celery(settings)
    assert app.conf.broker_url == redis_url
    summary = _run_scene_summary(app)
    assert summary["scene_id"] == "tabletop" and "cube" in summary["bodies"]
    import redis

    # the result went through the Redis backend, not a local shortcut
    keys = redis.Redis.from_url(redis_url).keys("celery-task-meta-*")
    assert keys


def test_unknown_scene_fails_the_task_with_its_reason(tmp_path: Path):
    app = make_celery(Settings(data_dir=tmp_path / "var" / "data"))
    with start_worker(app, pool="threads", concurrency=1, perform_ping_check=False, shutdown_timeout=20):
        result = app.send_task("vrdagger.scenes.summary", args=["nope"], queue="default")
        with pytest.raises(Exception, match="unknown scene 'nope'"):
            result.get(timeout=60)
