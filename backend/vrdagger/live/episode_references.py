"""The rows a session's episodes reference, and which of them a database lacks.

An episode row references its task and embodiment (the catalog: `vrdagger.sim.catalog.sync_catalog`, which the
backend runs at its start), its operator (a `users` row, or None) and its session (the `operator_sessions` row
created with the session, for which the socket was opened). A process that records into a database it did not
set up (the `live` worker) checks them before the session starts: one whose rows are missing streams without
recording and says why, instead of failing at its first episode.
"""

from __future__ import annotations

from vrdagger.data.database import Database
from vrdagger.live.config import LiveConfig


def missing_references(database: Database, session_id: str, config: LiveConfig) -> list[str]:
    """Descriptions ("task 'valve'", ...) of the referenced rows `database` lacks; [] when all exist."""
    from vrdagger.data.models import Embodiment, OperatorSession, Task, User

    wanted = (
        (Task, config.task, "task"),
        (Embodiment, config.embodiment, "embodiment"),
        (User, config.operator_id, "operator"),
        (OperatorSession, session_id, "session"),
    )
    with database.session() as db:
        return [f"{name} {key!r}" for model, key, name in wanted if key is not None and db.get(model, key) is None]
