"""Random secrets (tokens, pairing codes) and the keyed digests stored in their place: HMAC-SHA256 under
SECRET_KEY, so a copy of the database signs nobody in, and nobody can tell a 6-digit code from its digest."""

from __future__ import annotations

import hashlib
import hmac
import secrets


def new_token() -> str:
    return secrets.token_urlsafe(32)


def new_code(digits: int = 6) -> str:
    return f"{secrets.randbelow(10**digits):0{digits}d}"


def digest(secret: str, key: str) -> str:
    return hmac.new(key.encode(), secret.encode(), hashlib.sha256).hexdigest()
