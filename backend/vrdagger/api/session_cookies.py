"""The cookies a signed-in browser holds: the session (HttpOnly) and its CSRF token (readable by the page)."""

from __future__ import annotations

from fastapi import Request, Response

from vrdagger.accounts.credentials import LIFETIMES, Issued
from vrdagger.api.auth_deps import CSRF_COOKIE, SESSION_COOKIE


def _secure(request: Request) -> bool:
    """Secure cookies under `vrdagger up --tls`: a browser would not send them back over plain http."""
    return request.url.scheme == "https"


def set_session_cookies(request: Request, response: Response, issued: Issued) -> None:
    max_age = int(LIFETIMES[issued.credential.kind].total_seconds())
    secure = _secure(request)
    response.set_cookie(
        SESSION_COOKIE, issued.secret, max_age=max_age, httponly=True, secure=secure, samesite="strict", path="/"
    )
    csrf = issued.credential.csrf_token or ""
    response.set_cookie(CSRF_COOKIE, csrf, max_age=max_age, httponly=False, secure=secure, samesite="strict", path="/")


def clear_session_cookies(response: Response) -> None:
    response.delete_cookie(SESSION_COOKIE, path="/")
    response.delete_cookie(CSRF_COOKIE, path="/")
