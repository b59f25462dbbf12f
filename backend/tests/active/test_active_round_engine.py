"""A whole small round, stage by stage, in one process: rollouts -> traces -> snippets and media -> synthetic
review and takeovers -> the round's budget spent -> retraining on demos + corrections -> the next round."""

from __future__ import annotations

import shutil

import pytest

from vrdagger.active.budgets import RoundBudgets
from vrdagger.active.loop_settings import LoopSettings
from vrdagger.active.retraining import next_round, retrain
from vrdagger.active.round_engine import prepare_review, roll_out, rollout_batches, start_round, to_review
from vrdagger.active.synthetic_round import operate
from vrdagger.data.database import Database
from vrdagger.data.models import CollectionTime, Episode, ReviewDecision, Round, Snippet
from vrdagger.data.recovery import verify
from vrdagger.policy.jobs.place import DataPlace
from vrdagger.sim.catalog import sync_catalog

TINY_TRAIN = {"preset": "tiny", "epochs": 2}


@pytest.fixture
def place(tmp_path, sqlite_template, valve_policy) -> DataPlace:
    db_path = tmp_path / "db.sqlite"
    shutil.copy(sqlite_template, db_path)
    place = DataPlace(tmp_path / "data", f"sqlite:///{db_path}")
    database = Database(place.database_url)
    sync_catalog(database)
    database.dispose()
    (place.data_dir / "runs").mkdir(parents=True)
    shutil.copy(valve_policy[1], place.data_dir / "runs" / "base.pt")
    return place


@pytest.mark.parametrize("method", ["corrective", "hil"])
def test_a_round_from_rollouts_to_the_next_round(place, method):
    budgets = RoundBudgets(corrections_per_round=2, reviews_per_batch=3, retrain_after_samples=2)
    settings = LoopSettings(
        method=method, rollouts_per_batch=4, batch_size=2, num_envs=2, nthread=1, train=TINY_TRAIN, demos=4
    )
    round_id = start_round(place, "valve", "runs/base.pt", budgets, settings, seed=100)
    assert start_round(place, "valve", "runs/base.pt", budgets, settings, seed=100) == round_id  # a retry
    batches = rollout_batches(place, round_id)
    assert batches == [[100, 101], [102, 103]]
    ids = [episode for seeds in batches for episode in roll_out(place, round_id, seeds)]
    assert roll_out(place, round_id, batches[0]) == ids[:2]  # redelivered: nothing new
    queue = to_review(place, round_id)
    assert 0 < len(queue) <= 3
    shown = [prepare_review(place, round_id, episode) for episode in queue]
    assert shown == ([3] * len(queue) if method == "corrective" else [0] * len(queue))
    report = operate(place, round_id, queue)
    database = Database(place.database_url)
    try:
        with database.session() as db:
            decisions = db.query(ReviewDecision).filter(ReviewDecision.round_id == round_id).all()
            corrections = db.query(Episode).filter(Episode.round_id == round_id, Episode.kind != "rollout").all()
            assert len(decisions) == len(report.reviewed) and len(corrections) == len(report.corrections)
            assert {d.correction_episode_id for d in decisions if d.decision == "picked"} == {c.id for c in corrections}
            assert {c.kind for c in corrections} <= {"correction" if method == "corrective" else "hil_correction"}
            timed = {t.episode_id for t in db.query(CollectionTime).filter(CollectionTime.round_id == round_id)}
            assert timed == {c.id for c in corrections} | set(report.rejected)
            if method == "corrective":
                assert db.query(Snippet).count() == 3 * len(queue)
            status = db.get_one(Round, round_id).status
        assert verify(place.store, database).ok
    finally:
        database.dispose()
    assert operate(place, round_id, queue).reviewed == []  # redelivered: nothing is reviewed twice
    if not report.spent:
        pytest.skip(
            f"the tiny policy's {len(queue)} failures did not spend a budget (picked {len(report.corrections)})"
        )
    assert status == "training"
    checkpoint, n_corrections = retrain(place, round_id)
    assert n_corrections == len(report.corrections)
    following = next_round(place, round_id, checkpoint)
    assert following != round_id and rollout_batches(place, following)[0][0] == 100 + 1_000_000
