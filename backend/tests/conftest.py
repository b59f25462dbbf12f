from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from sqlalchemy import text

from vrdagger.api.app import create_app
from vrdagger.data.database import Database
from vrdagger.data.migrate import upgrade
from vrdagger.data.models import Base
from vrdagger.settings import Settings
from vrdagger.testing.accounts import TEST_PASSWORD, signed_in
from vrdagger.testing.services import postgres_server, redis_server

# ---- test tiers: `make test-fast` runs `-m "not services and not slow"` -----------------------------------
# A test is marked `services` here, from what it asks for, so no test file has to remember to: the fixtures that
# start a real server, and the PostgreSQL half of every fixture parametrized over databases (it reaches the
# server through request.getfixturevalue, which leaves no trace in the test's fixture names).
SERVICE_FIXTURES = frozenset({"redis_url", "postgres_url", "migrated_postgres", "fresh_postgres_url"})


def _needs_services(item: pytest.Item) -> bool:
    if SERVICE_FIXTURES & set(getattr(item, "fixturenames", ())):
        return True
    callspec = getattr(item, "callspec", None)
    params = callspec.params.values() if callspec is not None else ()
    return any(isinstance(value, str) and value == "postgresql" for value in params)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if _needs_services(item):
            item.add_marker(pytest.mark.services)


@pytest.fixture
def settings(tmp_path: Path) -> Settings:
    return Settings(
        data_dir=tmp_path / "var" / "data", frontend_dist=tmp_path / "no-frontend", admin_password=TEST_PASSWORD
    )


@pytest.fixture
def client(settings: Settings):
    with signed_in(create_app(settings)) as test_client:
        yield test_client


@pytest.fixture(scope="session")
def redis_url():
    with redis_server() as url:
        yield url


@pytest.fixture(scope="session")
def postgres_url():
    with postgres_server() as url:
        yield url


@pytest.fixture
def fresh_postgres_url():
    """A PostgreSQL database of this test's own, empty: for a test that migrates from scratch (the session's
    database is already at head). Ask for it rather than calling postgres_server(), so the test is marked."""
    with postgres_server() as url:
        yield url


# ---- the same tests on a real SQLite file and on a real PostgreSQL database ---------------------------------
@pytest.fixture(scope="session")
def sqlite_template(tmp_path_factory) -> Path:
    """One migrated SQLite file, copied for each test (migrating costs more than copying)."""
    path = tmp_path_factory.mktemp("sqlite-template") / "template.db"
    upgrade(f"sqlite:///{path}")
    return path


@pytest.fixture(scope="session")
def migrated_postgres(postgres_url: str) -> str:
    upgrade(postgres_url)
    return postgres_url


def _truncate_all(url: str) -> None:
    database = Database(url)
    try:
        with database.engine.begin() as connection:
            names = ", ".join(f'"{table.name}"' for table in Base.metadata.sorted_tables)
            connection.execute(text(f"TRUNCATE {names} CASCADE"))
    finally:
        database.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request, tmp_path: Path, sqlite_template: Path) -> str:
    if request.param == "sqlite":
        path = tmp_path / "vrdagger.db"
        shutil.copy(sqlite_template, path)
        return f"sqlite:///{path}"
    url = request.getfixturevalue("migrated_postgres")
    _truncate_all(url)
    return url


# ---- a tiny trained Valve policy, shared by the policy, active-loop and active API suites --------------------
@pytest.fixture(scope="session")
def tiny_valve(tmp_path_factory):
    """The tiny Valve policy of `vrdagger.testing.tiny_policy`, trained once per session: it fails, which is what
    review needs. (the training's result, the demos)"""
    from vrdagger.testing.tiny_policy import train_tiny_valve_policy

    return train_tiny_valve_policy(tmp_path_factory.mktemp("valve"))


@pytest.fixture(scope="session")
def valve_checkpoint(tiny_valve) -> Path:
    """The tiny Valve policy's final checkpoint."""
    return tiny_valve[0].final_checkpoint
