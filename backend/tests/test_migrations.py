"""Migrations on a real SQLite file and a real PostgreSQL database."""

from __future__ import annotations

from sqlalchemy import create_engine, inspect

from vrdagger.data.database import Database
from vrdagger.data.migrate import current_revision, head_revision, upgrade
from vrdagger.data.models import Base, OperatorSession


def _check_schema_matches_models(url: str) -> None:
    upgrade(url)
    upgrade(url)  # idempotent: a second start changes nothing
    assert current_revision(url) == head_revision()
    engine = create_engine(url)
    try:
        inspector = inspect(engine)
        for table in Base.metadata.sorted_tables:
            columns = {column["name"] for column in inspector.get_columns(table.name)}
            assert columns == {column.name for column in table.columns}, table.name
    finally:
        engine.dispose()
    database = Database(url)
    try:
        with database.session() as db:
            db.add(OperatorSession(scene_id="tabletop"))
        with database.session() as db:
            assert db.query(OperatorSession).count() == 1
    finally:
        database.dispose()


def test_sqlite(tmp_path):
    _check_schema_matches_models(f"sqlite:///{tmp_path / 'sub' / 'db.sqlite'}")


def test_postgresql(postgres_url):
    _check_schema_matches_models(postgres_url)
