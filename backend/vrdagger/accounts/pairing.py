"""Headset pairing (device-code style): a signed-in user asks for a 6-digit code, types it into the headset within
minutes, once; the headset gets a session of its own, which revoking the code ends.

A 6-digit code is guessable by brute force, so claims are rate limited (api: accounts.rate_limit) and a code
lives only PAIRING_LIFETIME.
"""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Literal

from sqlalchemy import select
from sqlalchemy.orm import Session

from vrdagger.accounts.credentials import Issued, issue, revoke
from vrdagger.accounts.secrets_digest import digest, new_code
from vrdagger.data.models import Credential, PairingCode, User, utc_now
from vrdagger.data.models.base import as_utc

PAIRING_LIFETIME = timedelta(minutes=5)
CODE_DIGITS = 6


class UnknownPairing(LookupError):
    pass


def create_code(db: Session, user: User, key: str) -> tuple[PairingCode, str]:
    """A new code for `user` (the row and the code itself, shown once); the user's earlier unclaimed codes lapse."""
    now = utc_now()
    for earlier in db.scalars(_open_codes(db, now).where(PairingCode.user_id == user.id)):
        earlier.revoked_at = now
    code = new_code(CODE_DIGITS)
    row = PairingCode(user_id=user.id, code_digest=digest(code, key), expires_at=now + PAIRING_LIFETIME)
    db.add(row)
    db.flush()
    return row, code


def claim(db: Session, code: str, key: str) -> Issued | None:
    """The headset's new session for a live, unclaimed `code`, or None."""
    now = utc_now()
    row = db.scalars(_open_codes(db, now).where(PairingCode.code_digest == digest(code, key))).first()
    if row is None:
        return None
    user = db.get(User, row.user_id)
    if user is None or user.disabled_at is not None:
        return None
    row.claimed_at = now
    return issue(db, user, "headset", key, pairing_id=row.id)


def revoke_pairing(db: Session, user: User, pairing_id: str) -> PairingCode:
    """Ends the code and the headset session it opened. Only its owner may (UnknownPairing otherwise)."""
    row = db.get(PairingCode, pairing_id)
    if row is None or row.user_id != user.id:
        raise UnknownPairing(f"no pairing {pairing_id!r} of yours")
    now = utc_now()
    if row.revoked_at is None:
        row.revoked_at = now
    for credential in db.scalars(select(Credential).where(Credential.pairing_id == row.id)):
        revoke(credential, now)
    return row


PairingState = Literal["waiting", "paired", "expired", "revoked"]


def pairing_state(row: PairingCode, now: datetime | None = None) -> PairingState:
    now = now or utc_now()
    if row.revoked_at is not None:
        return "revoked"
    if row.claimed_at is not None:
        return "paired"
    return "expired" if as_utc(row.expires_at) <= now else "waiting"


def _open_codes(db: Session, now: datetime):
    return select(PairingCode).where(
        PairingCode.claimed_at.is_(None), PairingCode.revoked_at.is_(None), PairingCode.expires_at > now
    )
