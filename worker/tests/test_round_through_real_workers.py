"""Whole rounds through real Celery workers with the synthetic operator: rollouts, traces, snippets, decisions,
takeovers, corrections in the dataset, retraining, the next round; then the database and the episode store agree.
Once on the embedded SQLite broker, once on Redis."""

from __future__ import annotations

from pathlib import Path

import pytest
from celery.contrib.testing.worker import start_worker
from round_testing import SETTINGS, base_policy, prepared_round, wait_for_closed_rounds

from vrdagger.data.models import Episode, ReviewDecision, Round, Snippet
from vrdagger.data.recovery import verify
from vrdagger.settings import Settings
from vrdagger_worker.app import QUEUES, make_celery


@pytest.fixture(scope="module")
def policy(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("policy") / "base.pt"
    base_policy(path)
    return path


def _two_rounds(tmp_path: Path, policy: Path, redis_url: str | None) -> None:
    var = tmp_path / "var"
    place, round_id = prepared_round(var, policy)
    app = make_celery(Settings(data_dir=place.data_dir, redis_url=redis_url))
    from vrdagger_worker.tasks.rounds import run_round

    where = {"data_dir": str(place.data_dir), "database_url": place.database_url}
    # celery's type comment says start_worker returns an Iterable; @contextmanager makes it a context manager
    with start_worker(  # pyright: ignore[reportGeneralTypeIssues]
        app, pool="threads", concurrency=2, perform_ping_check=False, shutdown_timeout=30, queues=list(QUEUES)
    ):
        app.set_current()  # the workflow's signatures (by task name) send through this app, not the default one
        run_round(round_id, where, synthetic=True, rounds=2).apply_async()
        first, second = wait_for_closed_rounds(place, 2, timeout_s=600)
    assert (first.id, first.index, second.index) == (round_id, 1, 2)
    with place.open_database() as database:
        with database.session() as db:
            for row in (first, second):
                rollouts = db.query(Episode).filter(Episode.round_id == row.id, Episode.kind == "rollout").all()
                assert len(rollouts) % SETTINGS.rollouts_per_batch == 0 and len({r.seed for r in rollouts}) == len(
                    rollouts
                )
                decisions = db.query(ReviewDecision).filter(ReviewDecision.round_id == row.id).all()
                corrections = db.query(Episode).filter(Episode.round_id == row.id, Episode.kind == "correction").all()
                assert len(corrections) == 2 and all(c.status == "finalised" for c in corrections)
                assert {d.correction_episode_id for d in decisions if d.decision == "picked"} == {
                    c.id for c in corrections
                }
                for decision in decisions:
                    assert db.query(Snippet).filter(Snippet.episode_id == decision.episode_id).count() == 3
            third = db.query(Round).filter(Round.index == 3).one()
            assert third.status == "open" and third.config["checkpoint"] == f"runs/round-{second.id}/policy.pt"
            assert (place.data_dir / third.config["checkpoint"]).is_file()
        report = verify(place.store, database)
        assert report.ok, report


def test_two_rounds_on_the_embedded_broker(tmp_path, policy):
    _two_rounds(tmp_path, policy, None)


def test_two_rounds_on_redis(tmp_path, policy, empty_redis_url):
    _two_rounds(tmp_path, policy, empty_redis_url)
