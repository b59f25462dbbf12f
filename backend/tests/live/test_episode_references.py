"""The rows a session's episodes reference, checked against a real database before a worker records."""

from __future__ import annotations

import shutil

from live_testing import operator_session

from vrdagger.data.database import Database
from vrdagger.live.config import LiveConfig
from vrdagger.live.episode_references import missing_references


def test_missing_rows_are_named_until_the_catalog_and_the_session_exist(tmp_path, sqlite_template):
    path = tmp_path / "db.sqlite"
    shutil.copy(sqlite_template, path)
    database = Database(f"sqlite:///{path}")
    try:
        config = LiveConfig(task="valve", operator_id="nobody")
        assert missing_references(database, "s-1", config) == [
            "task 'valve'",
            "embodiment 'xhand_right'",
            "operator 'nobody'",
            "session 's-1'",
        ]
        from vrdagger.sim.catalog import sync_catalog

        sync_catalog(database)
        session_id = operator_session(database)
        assert missing_references(database, session_id, config) == ["operator 'nobody'"]
        assert missing_references(database, session_id, LiveConfig(task="valve")) == []
    finally:
        database.dispose()
