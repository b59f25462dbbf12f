"""rounds: method, rollout seed and run settings; review decisions: takeover step and review time; one snippet
per rank and one decision per rollout and round, enforced by the database (two workers cannot both insert one)

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-21
"""

import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("rounds", schema=None) as batch_op:
        batch_op.add_column(sa.Column("method", sa.String(length=16), nullable=False, server_default="corrective"))
        batch_op.add_column(sa.Column("seed", sa.Integer(), nullable=False, server_default="0"))
        batch_op.add_column(sa.Column("config", sa.JSON(), nullable=False, server_default="{}"))
        batch_op.create_check_constraint("ck_rounds_method", "method IN ('corrective', 'hil', 'bc')")
    with op.batch_alter_table("snippets", schema=None) as batch_op:
        batch_op.create_unique_constraint("uq_snippets_episode_rank", ["episode_id", "rank"])
    with op.batch_alter_table("review_decisions", schema=None) as batch_op:
        batch_op.add_column(sa.Column("takeover_step", sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column("review_s", sa.Float(), nullable=False, server_default="0"))
        batch_op.create_unique_constraint("uq_review_decisions_episode_round", ["episode_id", "round_id"])


def downgrade() -> None:
    with op.batch_alter_table("review_decisions", schema=None) as batch_op:
        batch_op.drop_constraint("uq_review_decisions_episode_round", type_="unique")
        batch_op.drop_column("review_s")
        batch_op.drop_column("takeover_step")
    with op.batch_alter_table("snippets", schema=None) as batch_op:
        batch_op.drop_constraint("uq_snippets_episode_rank", type_="unique")
    with op.batch_alter_table("rounds", schema=None) as batch_op:
        batch_op.drop_constraint("ck_rounds_method", type_="check")
        batch_op.drop_column("config")
        batch_op.drop_column("seed")
        batch_op.drop_column("method")
