"""Password hashing: argon2id through pwdlib, with its recommended parameters."""

from __future__ import annotations

from functools import lru_cache

from pwdlib import PasswordHash

MIN_LENGTH = 8


class WeakPassword(ValueError):
    pass


@lru_cache(maxsize=1)
def _hasher() -> PasswordHash:
    return PasswordHash.recommended()


def hash_password(password: str) -> str:
    if len(password) < MIN_LENGTH:
        raise WeakPassword(f"a password needs at least {MIN_LENGTH} characters")
    return _hasher().hash(password)


def verify_password(password: str, password_hash: str | None) -> bool:
    """False for a missing hash too, after the same work as a real check (no timing hint that a name exists)."""
    if password_hash is None:
        _hasher().hash(password)
        return False
    return _hasher().verify(password, password_hash)
