"""Who uses the system (operators, managers, admins) and their live sessions."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import DateTime, ForeignKey, String
from sqlalchemy.orm import Mapped, mapped_column

from vrdagger.data.models.base import Base, new_id, one_of, utc_now
from vrdagger.data.models.vocabularies import ROLES


class User(Base):
    __tablename__ = "users"
    __table_args__ = (one_of("role", ROLES, "ck_users_role"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    name: Mapped[str] = mapped_column(String(128), unique=True)
    role: Mapped[str] = mapped_column(String(16), default="operator")
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    # added in 0005: an argon2 hash (vrdagger.accounts.passwords); none means the account cannot log in
    password_hash: Mapped[str | None] = mapped_column(String(256))
    disabled_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))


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
