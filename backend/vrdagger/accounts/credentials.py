"""Credentials: issue one to a signed-in user, resolve the secret a client presents, revoke.

A cookie session and a headset session carry a CSRF token (the page sends it back in a header on every
state-changing request); a bearer token does not need one (a browser never attaches it by itself).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import select
from sqlalchemy.orm import Session

from vrdagger.accounts.secrets_digest import digest, new_token
from vrdagger.data.models import Credential, User, utc_now
from vrdagger.data.models.base import as_utc

# how long each kind lasts: a laptop's working day, a headset's session, a script's month
LIFETIMES = {"cookie": timedelta(hours=12), "headset": timedelta(hours=8), "bearer": timedelta(days=30)}


@dataclass(frozen=True)
class Issued:
    secret: str  # shown to the client once; only its digest is stored
    credential: Credential


def issue(db: Session, user: User, kind: str, key: str, *, pairing_id: str | None = None) -> Issued:
    secret = new_token()
    credential = Credential(
        user_id=user.id,
        kind=kind,
        secret_digest=digest(secret, key),
        csrf_token=None if kind == "bearer" else new_token(),
        expires_at=utc_now() + LIFETIMES[kind],
        pairing_id=pairing_id,
    )
    db.add(credential)
    db.flush()
    return Issued(secret, credential)


def resolve(db: Session, secret: str, key: str, now: datetime | None = None) -> tuple[Credential, User] | None:
    """The live credential and its enabled user for `secret`; None when unknown, expired, revoked or disabled."""
    now = now or utc_now()
    row = db.execute(
        select(Credential, User)
        .join(User, User.id == Credential.user_id)
        .where(Credential.secret_digest == digest(secret, key))
    ).first()
    if row is None:
        return None
    credential, user = row
    if credential.revoked_at is not None or as_utc(credential.expires_at) <= now or user.disabled_at is not None:
        return None
    return credential, user


def revoke(credential: Credential, now: datetime | None = None) -> None:
    if credential.revoked_at is None:
        credential.revoked_at = now or utc_now()
