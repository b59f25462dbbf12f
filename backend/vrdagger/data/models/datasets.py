"""Derived datasets (e.g. retargeted to another embodiment) and where they came from."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, DateTime, ForeignKey, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from vrdagger.data.models.base import Base, new_id, one_of, utc_now
from vrdagger.data.models.vocabularies import JOB_STATUSES


class Dataset(Base):
    """A derived dataset (e.g. retargeted to another embodiment) and where it came from."""

    __tablename__ = "datasets"
    __table_args__ = (one_of("status", JOB_STATUSES, "ck_datasets_status"),)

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
