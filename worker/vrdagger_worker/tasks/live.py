"""The `live` queue: one long-running task per live session, hosting `vrdagger.teleop.LiveSessionActor`.

The backend's websocket and this task talk through Redis (`vrdagger.teleop.bus`); the task ends when the
backend sends a stop message or when no message arrived for `idle_timeout_s` (the session was abandoned).
"""

from __future__ import annotations

from celery import shared_task

from vrdagger.settings import get_settings
from vrdagger.teleop.bus import ActorRunner, RedisActorEndpoint
from vrdagger.teleop.live_session import LiveConfig, LiveSessionActor


@shared_task(name="vrdagger.live.run_session", acks_late=False)
def run_session(session_id: str, config: dict, idle_timeout_s: float = 60.0, redis_url: str | None = None) -> dict:
    settings = get_settings()
    url = redis_url or settings.redis_url
    if not url:
        raise RuntimeError("the live queue needs REDIS_URL (the embedded default runs sessions in-process)")
    recorder_factory = None
    try:
        from vrdagger.data.database import Database
        from vrdagger.teleop.recording import store_recorder_factory

        recorder_factory = store_recorder_factory(settings.data_dir, Database(settings.resolved_database_url))
    except Exception:  # noqa: BLE001 - a session without a store still streams; the summary says so
        recorder_factory = None
    endpoint = RedisActorEndpoint(url, session_id)
    actor = LiveSessionActor(session_id, LiveConfig(**config), recorder_factory=recorder_factory)
    endpoint.heartbeat()
    try:
        return ActorRunner(actor, endpoint, idle_timeout_s=idle_timeout_s, heartbeat=endpoint.heartbeat).run()
    finally:
        actor.close()
        endpoint.clear()
        endpoint.close()
