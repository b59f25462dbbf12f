"""SQLAlchemy 2 models. Every change here comes with an alembic migration in data/migrations/versions/.

The DDL is portable: strings, integers, floats, booleans, timestamps with time zone and JSON only, with named
CHECK constraints for the closed vocabularies below, so the same migrations run on SQLite and PostgreSQL.
The episode store (data/store.py) holds the per-step arrays; these tables hold what is searched and counted.
"""

from __future__ import annotations

import uuid
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    CheckConstraint,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    MetaData,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

# Closed vocabularies (checked in the database and in the API).
ROLES = ("operator", "manager", "admin")
EPISODE_KINDS = ("demo", "rollout", "correction", "hil_correction", "intervention")
EPISODE_STATUSES = ("recording", "finalised", "interrupted")
SEGMENT_ACTORS = ("policy", "human")
DECISIONS = ("picked", "rejected", "discarded")
METHODS = ("corrective", "hil", "bc")  # how a round collects its samples (vrdagger.active.methods)
DIFFICULTIES = ("default", "hard")
JOB_STATUSES = ("pending", "running", "done", "failed")


def new_id() -> str:
    return uuid.uuid4().hex


def utc_now() -> datetime:
    return datetime.now(UTC)


def _one_of(column: str, values: tuple[str, ...], name: str) -> CheckConstraint:
    quoted = ", ".join(f"'{value}'" for value in values)
    return CheckConstraint(f"{column} IN ({quoted})", name=name)


# Named foreign keys: SQLite's batch migrations can only drop or alter constraints that have names.
NAMING = {"fk": "fk_%(table_name)s_%(column_0_name)s", "ix": "ix_%(table_name)s_%(column_0_name)s"}


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING)
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON}


class User(Base):
    __tablename__ = "users"
    __table_args__ = (_one_of("role", ROLES, "ck_users_role"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    name: Mapped[str] = mapped_column(String(128), unique=True)
    role: Mapped[str] = mapped_column(String(16), default="operator")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class OperatorSession(Base):
    """A live session: one operator (or synthetic client) on one scene, streamed over a websocket."""

    __tablename__ = "operator_sessions"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    scene_id: Mapped[str] = mapped_column(String(64), index=True)
    status: Mapped[str] = mapped_column(String(16), default="created")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    # added in 0002; nullable so that the skeleton's sessions (no operator, no embodiment) stay valid
    user_id: Mapped[str | None] = mapped_column(ForeignKey("users.id", ondelete="SET NULL"), index=True)
    embodiment_id: Mapped[str | None] = mapped_column(ForeignKey("embodiments.id", ondelete="SET NULL"))
    ended_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))


class Task(Base):
    __tablename__ = "tasks"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(128))
    description: Mapped[str] = mapped_column(Text, default="")
    subtasks: Mapped[list[Any]] = mapped_column(JSON, default=list)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class Scene(Base):
    __tablename__ = "scenes"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    task_id: Mapped[str | None] = mapped_column(ForeignKey("tasks.id", ondelete="SET NULL"), index=True)
    name: Mapped[str] = mapped_column(String(128))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class Embodiment(Base):
    __tablename__ = "embodiments"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(128))
    n_joints: Mapped[int] = mapped_column(Integer)
    joint_names: Mapped[list[Any]] = mapped_column(JSON, default=list)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class Round(Base):
    """One DAgger round of one task: collect `target_samples` new samples, then retrain."""

    __tablename__ = "rounds"
    __table_args__ = (
        UniqueConstraint("task_id", "index", name="uq_rounds_task_index"),
        _one_of("status", ("open", "training", "closed"), "ck_rounds_status"),
        _one_of("method", METHODS, "ck_rounds_method"),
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
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))


class Budget(Base):
    """A limit a manager sets (samples, operator seconds, reviews) and how much of it is used."""

    __tablename__ = "budgets"
    __table_args__ = (
        _one_of("resource", ("samples", "operator_seconds", "reviews", "episodes"), "ck_budgets_resource"),
    )

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    task_id: Mapped[str | None] = mapped_column(ForeignKey("tasks.id", ondelete="CASCADE"), index=True)
    round_id: Mapped[str | None] = mapped_column(ForeignKey("rounds.id", ondelete="CASCADE"), index=True)
    resource: Mapped[str] = mapped_column(String(32))
    limit: Mapped[float] = mapped_column(Float)
    used: Mapped[float] = mapped_column(Float, default=0.0)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class TrainingRun(Base):
    __tablename__ = "training_runs"
    __table_args__ = (_one_of("status", JOB_STATUSES, "ck_training_runs_status"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    task_id: Mapped[str | None] = mapped_column(ForeignKey("tasks.id", ondelete="SET NULL"), index=True)
    round_id: Mapped[str | None] = mapped_column(ForeignKey("rounds.id", ondelete="SET NULL"), index=True)
    status: Mapped[str] = mapped_column(String(16), default="pending")
    config: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    episode_ids: Mapped[list[Any]] = mapped_column(JSON, default=list)
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    curve: Mapped[list[Any]] = mapped_column(JSON, default=list)  # [{"epoch":, "loss":}, ...]
    error: Mapped[str | None] = mapped_column(Text)
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))


class Checkpoint(Base):
    __tablename__ = "checkpoints"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    training_run_id: Mapped[str | None] = mapped_column(ForeignKey("training_runs.id", ondelete="SET NULL"), index=True)
    path: Mapped[str] = mapped_column(String(512))  # relative to DATA_DIR
    epoch: Mapped[int] = mapped_column(Integer, default=0)
    step: Mapped[int] = mapped_column(Integer, default=0)
    loss: Mapped[float | None] = mapped_column(Float)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class Evaluation(Base):
    __tablename__ = "evaluations"
    __table_args__ = (_one_of("difficulty", DIFFICULTIES, "ck_evaluations_difficulty"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    checkpoint_id: Mapped[str] = mapped_column(ForeignKey("checkpoints.id", ondelete="CASCADE"), index=True)
    task_id: Mapped[str | None] = mapped_column(ForeignKey("tasks.id", ondelete="SET NULL"), index=True)
    difficulty: Mapped[str] = mapped_column(String(16), default="default")
    n_episodes: Mapped[int] = mapped_column(Integer)
    success_rate: Mapped[float] = mapped_column(Float)
    subtask_success: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)


class Dataset(Base):
    """A derived dataset (e.g. retargeted to another embodiment) and where it came from."""

    __tablename__ = "datasets"
    __table_args__ = (_one_of("status", JOB_STATUSES, "ck_datasets_status"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    name: Mapped[str] = mapped_column(String(128))
    kind: Mapped[str] = mapped_column(String(32), default="retarget")
    source_filter: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
    source_episode_ids: Mapped[list[Any]] = mapped_column(JSON, default=list)
    embodiment_id: Mapped[str | None] = mapped_column(ForeignKey("embodiments.id", ondelete="SET NULL"))
    status: Mapped[str] = mapped_column(String(16), default="pending")
    error: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))


class Episode(Base):
    """One recorded attempt. Its steps live in the store at `store_path` (relative to DATA_DIR)."""

    __tablename__ = "episodes"
    __table_args__ = (
        _one_of("kind", EPISODE_KINDS, "ck_episodes_kind"),
        _one_of("status", EPISODE_STATUSES, "ck_episodes_status"),
        _one_of("difficulty", DIFFICULTIES, "ck_episodes_difficulty"),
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
        _one_of("actor", SEGMENT_ACTORS, "ck_segments_actor"),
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
        _one_of("decision", DECISIONS, "ck_review_decisions_decision"),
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
