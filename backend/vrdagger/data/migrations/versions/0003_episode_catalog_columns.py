"""episodes: task_id, scene_id and embodiment_id backfilled from the `extra` of each episode's stored metadata

The live recorder used to keep these in meta.json's `extra` (while they could not be foreign keys), and readers
fell back to it when the column was empty. Readers now take the columns only; this fills them for old rows,
where the catalog row the value names exists (otherwise the column stays NULL). Columns already set are kept.

The metadata is read under DATA_DIR: the alembic config attribute "data_dir" when the caller sets it, else the
settings' DATA_DIR. Rows whose directory is missing or unreadable are left as they are.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-20
"""

import json
from pathlib import Path

import sqlalchemy as sa
from alembic import context, op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None

CATALOG = {"task_id": "tasks", "scene_id": "scenes", "embodiment_id": "embodiments"}  # column -> catalog table


def _data_dir() -> Path:
    given = context.config.attributes.get("data_dir")
    if given is not None:
        return Path(given)
    from vrdagger.settings import get_settings

    return get_settings().data_dir


def _stored_extra(data_dir: Path, episode_id: str, store_path: str | None) -> dict:
    """`extra` of the episode's meta.json: finalised (at store_path or its usual place) or still recording."""
    root = data_dir.resolve()
    for relative in (store_path, f"episodes/{episode_id[:2]}/{episode_id}", f"episodes/.recording/{episode_id}"):
        if not relative:
            continue
        path = (root / relative / "meta.json").resolve()
        if not path.is_relative_to(root):  # a stored path is never trusted to leave DATA_DIR
            continue
        try:
            extra = json.loads(path.read_text()).get("extra")
        except (OSError, ValueError, AttributeError):
            continue
        return extra if isinstance(extra, dict) else {}
    return {}


def upgrade() -> None:
    bind = op.get_bind()
    episodes = sa.table("episodes", sa.column("id"), sa.column("store_path"), *map(sa.column, CATALOG))
    known = {
        column: set(bind.execute(sa.text(f"SELECT id FROM {table}")).scalars())  # noqa: S608 - constants
        for column, table in CATALOG.items()
    }
    incomplete = sa.or_(*(episodes.c[column].is_(None) for column in CATALOG))
    rows = bind.execute(sa.select(episodes).where(incomplete)).mappings().all()
    data_dir = _data_dir()
    for row in rows:
        extra = _stored_extra(data_dir, row["id"], row["store_path"])
        values = {
            column: extra[column]
            for column in CATALOG
            if row[column] is None and isinstance(extra.get(column), str) and extra[column] in known[column]
        }
        if values:
            bind.execute(episodes.update().where(episodes.c.id == row["id"]).values(**values))


def downgrade() -> None:
    pass  # the filled columns are as valid at 0002: nothing to undo
