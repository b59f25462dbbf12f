"""The first admin, on a database without one: ADMIN_NAME with ADMIN_PASSWORD, or with a generated password
that is printed once (a bare `make up` then has an account nobody else knows, never a fixed default)."""

from __future__ import annotations

import secrets

from vrdagger.accounts.users import ensure_first_admin
from vrdagger.data.database import Database
from vrdagger.settings import Settings


def create_first_admin(database: Database, settings: Settings) -> str | None:
    """The line to print when an admin was created (with the generated password, if one was), else None."""
    password = settings.admin_password or secrets.token_urlsafe(12)
    with database.session() as db:
        user = ensure_first_admin(db, settings.admin_name, password)
    if user is None:
        return None
    if settings.admin_password:
        return f"created the first admin {user.name!r} (password from ADMIN_PASSWORD)"
    return f"created the first admin {user.name!r} with the password {password}  (shown once: note it, or change it)"
