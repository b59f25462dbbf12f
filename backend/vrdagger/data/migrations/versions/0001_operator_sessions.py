"""operator sessions

Revision ID: 0001
Revises:
Create Date: 2026-12-13
"""

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "operator_sessions",
        sa.Column("id", sa.String(32), primary_key=True),
        sa.Column("scene_id", sa.String(64), nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
    )
    op.create_index("ix_operator_sessions_scene_id", "operator_sessions", ["scene_id"])


def downgrade() -> None:
    op.drop_index("ix_operator_sessions_scene_id", "operator_sessions")
    op.drop_table("operator_sessions")
