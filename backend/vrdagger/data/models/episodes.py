"""Recorded episodes and their labelled segments; the steps themselves live in the episode store."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, Boolean, DateTime, Float, ForeignKey, Integer, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from vrdagger.data.models.base import Base, new_id, one_of, utc_now
from vrdagger.data.models.vocabularies import DIFFICULTIES, EPISODE_KINDS, EPISODE_STATUSES, SEGMENT_ACTORS


class Episode(Base):
    """One recorded attempt. Its steps live in the store at `store_path` (relative to DATA_DIR)."""

    __tablename__ = "episodes"
    __table_args__ = (
        one_of("kind", EPISODE_KINDS, "ck_episodes_kind"),
        one_of("status", EPISODE_STATUSES, "ck_episodes_status"),
        one_of("difficulty", DIFFICULTIES, "ck_episodes_difficulty"),
    )

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    kind: Mapped[str] = mapped_column(String(16), index=True)
    status: Mapped[str] = mapped_column(String(16), default="recording", index=True)
    task_id: Mapped[str | None] = mapped_column(ForeignKey("tasks.id", ondelete="SET NULL"), index=True)
    scene_id: Mapped[str | None] = mapped_column(String(64), index=True)
    embodiment_id: Mapped[str | None] = mapped_column(ForeignKey("embodiments.id", ondelete="SET NULL"))
    operator_id: Mapped[str | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"), index=True)
    session_id: Mapped[str | None] = mapped_column(ForeignKey("operator_sessions.id", ondelete="SET NULL"))
    round_id: Mapped[str | None] = mapped_column(ForeignKey("rounds.id", ondelete="SET NULL"), index=True)
    checkpoint_id: Mapped[str | None] = mapped_column(ForeignKey("checkpoints.id", ondelete="SET NULL"))
    # corrections: the rollout they correct and the step of that rollout where the human took over
    parent_episode_id: Mapped[str | None] = mapped_column(ForeignKey("episodes.id", ondelete="SET NULL"), index=True)
    takeover_step: Mapped[int | None] = mapped_column(Integer)
    # derived datasets: the episode this one was computed from
    dataset_id: Mapped[str | None] = mapped_column(ForeignKey("datasets.id", ondelete="CASCADE"), index=True)
    derived_from_id: Mapped[str | None] = mapped_column(ForeignKey("episodes.id", ondelete="SET NULL"))
    difficulty: Mapped[str] = mapped_column(String(16), default="default")
    seed: Mapped[int | None] = mapped_column(Integer)
    control_hz: Mapped[float] = mapped_column(Float, default=30.0)
    success: Mapped[bool | None] = mapped_column(Boolean)
    subtask_success: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    completion_time_s: Mapped[float | None] = mapped_column(Float)
    n_steps: Mapped[int] = mapped_column(Integer, default=0)
    duration_s: Mapped[float] = mapped_column(Float, default=0.0)
    cameras: Mapped[list[Any]] = mapped_column(JSON, default=list)
    store_path: Mapped[str | None] = mapped_column(String(512))
    notes: Mapped[str] = mapped_column(Text, default="")
    discarded: Mapped[bool] = mapped_column(Boolean, default=False, index=True)
    discard_reason: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now, index=True)
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))

    segments: Mapped[list[Segment]] = relationship(
        back_populates="episode", order_by="Segment.index", cascade="all, delete-orphan", passive_deletes=True
    )


class Segment(Base):
    """A labelled stretch of an episode's steps [start_step, end_step): who acted, and what it was.

    A discarded segment stays on disk and in this table; exports and training leave its steps out; undo by
    clearing `discarded`.
    """

    __tablename__ = "segments"
    __table_args__ = (
        UniqueConstraint("episode_id", "index", name="uq_segments_episode_index"),
        one_of("actor", SEGMENT_ACTORS, "ck_segments_actor"),
    )

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    episode_id: Mapped[str] = mapped_column(ForeignKey("episodes.id", ondelete="CASCADE"), index=True)
    index: Mapped[int] = mapped_column(Integer)
    actor: Mapped[str] = mapped_column(String(16))
    label: Mapped[str] = mapped_column(String(64), default="")
    start_step: Mapped[int] = mapped_column(Integer)
    end_step: Mapped[int | None] = mapped_column(Integer)  # None while the segment is still being recorded
    takeover_step: Mapped[int | None] = mapped_column(Integer)  # for corrections: the restored step
    success: Mapped[bool | None] = mapped_column(Boolean)
    notes: Mapped[str] = mapped_column(Text, default="")
    discarded: Mapped[bool] = mapped_column(Boolean, default=False)
    discard_reason: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)

    episode: Mapped[Episode] = relationship(back_populates="segments")
