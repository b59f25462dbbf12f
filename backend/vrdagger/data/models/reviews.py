"""The review of failed rollouts: the snippets shown to the operator, their decisions, the operator's time per
sample."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import DateTime, Float, ForeignKey, Integer, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from vrdagger.data.models.base import Base, new_id, one_of, utc_now
from vrdagger.data.models.vocabularies import DECISIONS


class Snippet(Base):
    """A short window of a failed rollout centred on an uncertainty peak, shown to the operator for review."""

    __tablename__ = "snippets"
    __table_args__ = (UniqueConstraint("episode_id", "rank", name="uq_snippets_episode_rank"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    episode_id: Mapped[str] = mapped_column(ForeignKey("episodes.id", ondelete="CASCADE"), index=True)
    centre_step: Mapped[int] = mapped_column(Integer)
    window_steps: Mapped[int] = mapped_column(Integer)
    uncertainty_peak: Mapped[float] = mapped_column(Float)
    rank: Mapped[int] = mapped_column(Integer)
    media_path: Mapped[str | None] = mapped_column(String(512))  # relative to DATA_DIR
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class ReviewDecision(Base):
    __tablename__ = "review_decisions"
    __table_args__ = (
        one_of("decision", DECISIONS, "ck_review_decisions_decision"),
        UniqueConstraint("episode_id", "round_id", name="uq_review_decisions_episode_round"),
    )

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    episode_id: Mapped[str] = mapped_column(ForeignKey("episodes.id", ondelete="CASCADE"), index=True)
    snippet_id: Mapped[str | None] = mapped_column(ForeignKey("snippets.id", ondelete="SET NULL"))
    reviewer_id: Mapped[str | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"))
    round_id: Mapped[str | None] = mapped_column(ForeignKey("rounds.id", ondelete="SET NULL"), index=True)
    decision: Mapped[str] = mapped_column(String(16))
    correction_episode_id: Mapped[str | None] = mapped_column(ForeignKey("episodes.id", ondelete="SET NULL"))
    takeover_step: Mapped[int | None] = mapped_column(Integer)  # where the correction starts (picked decisions)
    review_s: Mapped[float] = mapped_column(Float, default=0.0)  # watching + deciding, as measured or modelled
    notes: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class CollectionTime(Base):
    """Where the operator's time went for one sample (paper: data-collection time per sample)."""

    __tablename__ = "collection_times"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    episode_id: Mapped[str] = mapped_column(ForeignKey("episodes.id", ondelete="CASCADE"), unique=True)
    operator_id: Mapped[str | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"), index=True)
    round_id: Mapped[str | None] = mapped_column(ForeignKey("rounds.id", ondelete="SET NULL"), index=True)
    review_s: Mapped[float] = mapped_column(Float, default=0.0)
    alignment_s: Mapped[float] = mapped_column(Float, default=0.0)
    correction_s: Mapped[float] = mapped_column(Float, default=0.0)
    wall_clock_s: Mapped[float] = mapped_column(Float, default=0.0)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
