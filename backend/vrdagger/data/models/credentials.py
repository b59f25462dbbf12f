"""What signs a user in: login sessions and bearer tokens (one table: they differ only in how they travel), and
the short-lived codes that pair a headset with a signed-in laptop.

Only SHA-256 digests of the secrets are stored: a copy of the database signs nobody in.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import DateTime, ForeignKey, String
from sqlalchemy.orm import Mapped, mapped_column

from vrdagger.data.models.base import Base, new_id, one_of, utc_now
from vrdagger.data.models.vocabularies import CREDENTIAL_KINDS


class Credential(Base):
    """A signed-in client: a browser's cookie session, a headset paired by code, or a script's bearer token."""

    __tablename__ = "credentials"
    __table_args__ = (one_of("kind", CREDENTIAL_KINDS, "ck_credentials_kind"),)

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    user_id: Mapped[str] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    kind: Mapped[str] = mapped_column(String(16))
    secret_digest: Mapped[str] = mapped_column(String(64), unique=True)
    # a cookie session's CSRF token (sent back in a header on state-changing requests); none for bearer tokens
    csrf_token: Mapped[str | None] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    expires_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    revoked_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    # a headset's session names the pairing code that opened it, so revoking the code signs the headset out
    pairing_id: Mapped[str | None] = mapped_column(ForeignKey("pairing_codes.id", ondelete="SET NULL"))


class PairingCode(Base):
    """A 6-digit code a signed-in user shows on a laptop and types into a headset, once, within minutes."""

    __tablename__ = "pairing_codes"

    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    user_id: Mapped[str] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    code_digest: Mapped[str] = mapped_column(String(64), index=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utc_now)
    expires_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    claimed_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    revoked_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
