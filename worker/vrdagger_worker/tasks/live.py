"""The `live` queue: one long-running task per live session, hosting `vrdagger.live.actor.LiveSessionActor`.

The backend's websocket and this task talk through Redis (`vrdagger.live.bus`); the task ends when the
backend sends a stop message or when no message arrived for `idle_timeout_s` (the session was abandoned).
Settings (Redis URL, data directory, database) are those the Celery app was made with (`make_celery`).
"""

from __future__ import annotations

import logging

from celery import shared_task

from vrdagger.live.actor import LiveConfig, LiveSessionActor
from vrdagger.live.bus import ActorRunner, RedisActorEndpoint
from vrdagger.live.start_failure import answer_greeting, failure_frame
from vrdagger.settings import Settings, get_settings

log = logging.getLogger(__name__)


@shared_task(name="vrdagger.live.run_session", bind=True, acks_late=False)
def run_session(self, session_id: str, config: dict, idle_timeout_s: float = 60.0,
                redis_url: str | None = None) -> dict:
    settings = getattr(self.app.conf, "vrdagger_settings", None)
    settings = settings if isinstance(settings, Settings) else get_settings()
    url = redis_url or settings.redis_url
    if not url:
        raise RuntimeError("the live queue needs REDIS_URL (the embedded default runs sessions in-process)")
    endpoint = RedisActorEndpoint(url, session_id)
    endpoint.heartbeat()  # claim the session before the (slow) environment build
    database = None
    recorder_factory = None
    try:
        from vrdagger.data.database import Database
        from vrdagger.live.recording import store_recorder_factory

        database = Database(settings.resolved_database_url)
        recorder_factory = store_recorder_factory(settings.data_dir, database)
    except Exception:  # noqa: BLE001 - a session without a store still streams; the summary says so
        log.exception("live session %s: no episode store, the session will not record", session_id)
    actor = None
    try:
        try:
            live_config = LiveConfig(**config)
            policy = None
            if live_config.checkpoint is not None:  # torch loads only for a policy-driven session
                from vrdagger.policy.live_policy import LivePolicy

                policy = LivePolicy(live_config.checkpoint, seed=live_config.seed)
            actor = LiveSessionActor(session_id, live_config, recorder_factory=recorder_factory, policy=policy)
        except Exception as exc:
            log.exception("live session %s could not start", session_id)
            answer_greeting(endpoint, failure_frame(exc))  # the socket's ERROR 500, then the task fails
            raise
        summary = ActorRunner(actor, endpoint, idle_timeout_s=idle_timeout_s, heartbeat=endpoint.heartbeat).run()
        return {**summary, "recording": recorder_factory is not None}
    finally:
        endpoint.stop_reading()  # before the (slow) close: messages from here on are for a successor actor
        if actor is not None:
            actor.close()
        endpoint.clear()
        endpoint.close()
        if database is not None:
            database.dispose()
