"""Signing in and out: POST /api/auth/login (cookie session), /api/auth/tokens (bearer token for scripts),
/api/auth/logout, GET /api/auth/me. Login and token requests are rate limited per address and per name."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Request, Response

from vrdagger.accounts.credentials import issue, revoke
from vrdagger.accounts.rate_limit import AuthLimits, Limit
from vrdagger.accounts.users import authenticate
from vrdagger.api.auth_deps import SignedIn
from vrdagger.api.deps import DbSession
from vrdagger.api.schemas.accounts import Login, Me, TokenOut, UserOut
from vrdagger.api.schemas.common import SIGNED_IN_ERRORS, error
from vrdagger.api.session_cookies import clear_session_cookies, set_session_cookies
from vrdagger.data.models import Credential, User

# routes anyone may call (app.py includes this router without a role)
public = APIRouter(tags=["auth"])
# routes for a signed-in caller of any role
signed_in = APIRouter(tags=["auth"], responses=SIGNED_IN_ERRORS)

WRONG = "wrong user name or password, or the account is disabled"
LOGIN_ERRORS = {**error(401, WRONG), **error(429, "too many attempts: wait the Retry-After seconds")}


def limits(request: Request) -> AuthLimits:
    return request.app.state.auth_limits


def client_address(request: Request) -> str:
    return request.client.host if request.client is not None else "unknown"


def refuse_when_spent(*checks: tuple[Limit, str]) -> None:
    """429 with Retry-After when any (limit, key) has no tries left."""
    for limit, key in checks:
        if not limit.allows(key):
            retry = limit.retry_after_s(key)
            raise HTTPException(
                status_code=429,
                detail=f"too many attempts: try again in {retry} s",
                headers={"Retry-After": str(retry)},
            )


def enforce(*checks: tuple[Limit, str]) -> None:
    """Every try counts against every limit: 429 once any is spent."""
    refuse_when_spent(*checks)
    for limit, key in checks:
        limit.hit(key)


def _check_password(request: Request, db, body: Login) -> User:
    """Only a wrong password spends a try (per address and per name); once either is spent, even the right one
    waits."""
    auth_limits = limits(request)
    checks = ((auth_limits.login_per_address, client_address(request)), (auth_limits.login_per_name, body.name))
    refuse_when_spent(*checks)
    user = authenticate(db, body.name, body.password)
    if user is None:
        for limit, key in checks:
            limit.hit(key)
        raise HTTPException(status_code=401, detail=WRONG)
    return user


@public.post("/api/auth/login", response_model=Me, responses=LOGIN_ERRORS)
def login(body: Login, request: Request, response: Response, db: DbSession) -> Me:
    """Sign in with name and password: sets the session cookie and answers the CSRF token to send back."""
    user = _check_password(request, db, body)
    issued = issue(db, user, "cookie", request.app.state.settings.signing_key)
    set_session_cookies(request, response, issued)
    return Me(user=UserOut.of_row(user), csrf_token=issued.credential.csrf_token, kind="cookie")


@public.post("/api/auth/tokens", response_model=TokenOut, status_code=201, responses=LOGIN_ERRORS)
def create_token(body: Login, request: Request, db: DbSession) -> TokenOut:
    """A bearer token for a script or the Python client (`vrdagger client --token`, VRDAGGER_TOKEN)."""
    user = _check_password(request, db, body)
    issued = issue(db, user, "bearer", request.app.state.settings.signing_key)
    return TokenOut(token=issued.secret, expires_at=issued.credential.expires_at)


@signed_in.get("/api/auth/me", response_model=Me)
def me(caller: SignedIn, db: DbSession) -> Me:
    user = db.get(User, caller.user_id)
    if user is None:  # deleted between the two reads
        raise HTTPException(status_code=401, detail="sign in first")
    return Me(user=UserOut.of_row(user), csrf_token=caller.csrf_token, kind=caller.kind)  # type: ignore[arg-type]


@signed_in.post("/api/auth/logout", status_code=204)
def logout(caller: SignedIn, response: Response, db: DbSession) -> Response:
    """Revokes the credential this request came with (a cookie session, or the bearer token itself)."""
    credential = db.get(Credential, caller.credential_id)
    if credential is not None:
        revoke(credential)
    response = Response(status_code=204)
    clear_session_cookies(response)
    return response
