"""Fixtures for the dataset API tests: the app on a real SQLite file and on a real PostgreSQL database, and a
recorder writing real episodes into the same database and DATA_DIR."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import text

from vrdagger.api.app import create_app
from vrdagger.data.database import Database
from vrdagger.data.migrate import upgrade
from vrdagger.data.models import Base
from vrdagger.data.store import EpisodeStore
from vrdagger.settings import Settings

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))  # simdata: real MuJoCo episodes


@pytest.fixture(scope="session")
def api_sqlite_template(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("api-sqlite-template") / "template.db"
    upgrade(f"sqlite:///{path}")
    return path


@pytest.fixture(scope="session")
def api_migrated_postgres(postgres_url: str) -> str:
    upgrade(postgres_url)
    return postgres_url


@pytest.fixture(params=["sqlite", "postgresql"])
def api_database_url(request, tmp_path: Path, api_sqlite_template: Path) -> str:
    if request.param == "sqlite":
        path = tmp_path / "vrdagger.db"
        shutil.copy(api_sqlite_template, path)
        return f"sqlite:///{path}"
    url = request.getfixturevalue("api_migrated_postgres")
    database = Database(url)
    try:
        with database.engine.begin() as connection:
            names = ", ".join(f'"{table.name}"' for table in Base.metadata.sorted_tables)
            connection.execute(text(f"TRUNCATE {names} CASCADE"))
    finally:
        database.dispose()
    return url


@pytest.fixture
def api(tmp_path: Path, api_database_url: str):
    """(client, store, database) sharing one database and one DATA_DIR."""
    settings = Settings(data_dir=tmp_path / "var" / "data", database_url=api_database_url,
                        frontend_dist=tmp_path / "no-frontend")
    database = Database(api_database_url)
    with TestClient(create_app(settings)) as client:
        yield client, EpisodeStore(settings.data_dir), database
    database.dispose()
