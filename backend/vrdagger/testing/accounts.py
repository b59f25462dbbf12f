"""Signing tests in: a user of a given role with a real bearer token, through the real accounts code.

    with signed_in(create_app(settings), role="manager") as client:  # a started TestClient
        client.get("/api/rounds")

`token_for(app, name, role)` gives a token for a second user of the same app (a websocket test's stranger).
No password is hashed (argon2 costs ~0.1 s a time, and hundreds of tests sign in): the user gets its bearer
credential directly, and the token is checked by the same code as any other.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from fastapi import FastAPI
from fastapi.testclient import TestClient

from vrdagger.accounts.credentials import issue
from vrdagger.accounts.users import find_user
from vrdagger.data.models import User

TEST_PASSWORD = "correct horse battery staple"  # for tests that log in through /api/auth/login


def token_for(app: FastAPI, name: str, role: str = "operator", password: str | None = None) -> str:
    """A bearer token for user `name` (added with `role` when missing) of a started app."""
    from vrdagger.accounts.passwords import hash_password

    with app.state.database.session() as db:
        user = find_user(db, name)
        if user is None:
            user = User(name=name, role=role, password_hash=hash_password(password) if password else None)
            db.add(user)
            db.flush()
        return issue(db, user, "bearer", app.state.settings.signing_key).secret


def bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


@contextlib.contextmanager
def signed_in(app: FastAPI, role: str = "admin", name: str | None = None) -> Iterator[TestClient]:
    """A started TestClient of `app` whose every request carries a bearer token of a `role` user."""
    with TestClient(app) as client:
        client.headers.update(bearer(token_for(app, name or f"test-{role}", role)))
        yield client


def api_token(base_url: str, name: str = "admin", password: str = TEST_PASSWORD) -> str:
    """A bearer token from a running server (`http://host:port`), signed in by name and password: for tests and
    benchmarks that start the app as a real server, whose first admin has ADMIN_PASSWORD=`password`."""
    import json
    import urllib.request

    request = urllib.request.Request(
        f"{base_url}/api/auth/tokens",
        method="POST",
        data=json.dumps({"name": name, "password": password}).encode(),
        headers={"content-type": "application/json"},
    )
    with urllib.request.urlopen(request, timeout=30) as response:
        return json.load(response)["token"]
