"""Fixtures for the dataset tests: the same tests on a real SQLite file and on a real PostgreSQL database."""

from __future__ import annotations

from pathlib import Path

import pytest

from vrdagger.data.database import Database
from vrdagger.data.store import EpisodeStore


@pytest.fixture
def database(database_url: str):
    db = Database(database_url)
    yield db
    db.dispose()


@pytest.fixture
def store(tmp_path: Path) -> EpisodeStore:
    return EpisodeStore(tmp_path / "data")
