"""The active loop's rounds and the budgets that limit what they collect."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, DateTime, Float, ForeignKey, Integer, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from vrdagger.data.models.base import Base, new_id, one_of, utc_now
from vrdagger.data.models.vocabularies import METHODS


class Round(Base):
    """One DAgger round of one task: collect `target_samples` new samples, then retrain."""

    __tablename__ = "rounds"
    __table_args__ = (
        UniqueConstraint("task_id", "index", name="uq_rounds_task_index"),
        one_of("status", ("open", "training", "closed"), "ck_rounds_status"),
        one_of("method", METHODS, "ck_rounds_method"),
    )

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    task_id: Mapped[str] = mapped_column(ForeignKey("tasks.id", ondelete="CASCADE"), index=True)
    index: Mapped[int] = mapped_column(Integer)
    status: Mapped[str] = mapped_column(String(16), default="open")
    target_samples: Mapped[int] = mapped_column(Integer, default=50)
    max_reviews: Mapped[int] = mapped_column(Integer, default=25)
    method: Mapped[str] = mapped_column(String(16), default="corrective")
    seed: Mapped[int] = mapped_column(Integer, default=0)  # rollouts of the round use seeds from it
    config: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)  # how the round runs (active.LoopSettings)
    # the policy collecting this round; no foreign key, which would close a cycle rounds -> checkpoints ->
    # training_runs -> rounds
    checkpoint_id: Mapped[str | None] = mapped_column(String(32))
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    # who started it (added in 0005; none for rounds started by the command line)
    started_by_id: Mapped[str | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))


class Budget(Base):
    """A limit a manager sets (samples, operator seconds, reviews) and how much of it is used."""

    __tablename__ = "budgets"
    __table_args__ = (
        one_of("resource", ("samples", "operator_seconds", "reviews", "episodes"), "ck_budgets_resource"),
    )

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    task_id: Mapped[str | None] = mapped_column(ForeignKey("tasks.id", ondelete="CASCADE"), index=True)
    round_id: Mapped[str | None] = mapped_column(ForeignKey("rounds.id", ondelete="CASCADE"), index=True)
    resource: Mapped[str] = mapped_column(String(32))
    limit: Mapped[float] = mapped_column(Float)
    used: Mapped[float] = mapped_column(Float, default=0.0)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    # who set the limit last, and when (added in 0005)
    updated_by_id: Mapped[str | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    updated_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
