"""Fixtures for the active loop's database tests: a migrated SQLite file and a PostgreSQL database, a task,
and rows made through the real models."""

from __future__ import annotations

import pytest

from vrdagger.data.database import Database
from vrdagger.data.models import Episode, Task


@pytest.fixture
def database(database_url: str):
    db = Database(database_url)
    with db.session() as session:
        session.add(Task(id="valve", name="Valve"))
    yield db
    db.dispose()


@pytest.fixture
def add_episode(database: Database):
    """Add a finalised episode of the valve task; fields override the defaults. Returns its id."""

    def add(kind: str = "rollout", **fields) -> str:
        defaults = {"status": "finalised", "task_id": "valve", "n_steps": 160, "control_hz": 20.0}
        if kind == "rollout":
            defaults["success"] = False
        with database.session() as session:
            row = Episode(kind=kind, **(defaults | fields))
            session.add(row)
            session.flush()
            return row.id

    return add


@pytest.fixture(scope="session")
def valve_policy(valve_checkpoint):
    """The tiny Valve policy (tests/conftest.py), loaded: it fails, which is what review needs. (policy, checkpoint)"""
    from vrdagger.policy.checkpoint import load_policy

    return load_policy(valve_checkpoint), valve_checkpoint


@pytest.fixture
def valve_round(tmp_path, database):
    """The catalog, a Valve round "r1" and an episode store: where a round's rollouts go. (store, round id)"""
    from vrdagger.data.models import Round
    from vrdagger.data.store import EpisodeStore
    from vrdagger.sim.catalog import sync_catalog

    sync_catalog(database)
    with database.session() as session:
        session.add(Round(id="r1", task_id="valve", index=1))
    return EpisodeStore(tmp_path / "data"), "r1"
