"""Headset pairing: a signed-in operator asks for a code (POST /api/pairing), the headset claims it
(POST /api/auth/pair, no sign-in: that is the point; not under /api/pairing/, where it would
also be the {pairing_id} of GET and DELETE), the laptop can revoke it (DELETE /api/pairing/{id})."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Request, Response

from vrdagger.accounts.pairing import UnknownPairing, claim, create_code, pairing_state, revoke_pairing
from vrdagger.api.auth_deps import OperatorCaller
from vrdagger.api.deps import DbSession, Hex32Path
from vrdagger.api.routes.auth import client_address, enforce, limits
from vrdagger.api.schemas.accounts import Me, PairingClaim, PairingCreated, PairingOut, UserOut
from vrdagger.api.schemas.common import error
from vrdagger.api.session_cookies import set_session_cookies
from vrdagger.data.models import PairingCode, User

public = APIRouter(tags=["pairing"])
router = APIRouter(tags=["pairing"])  # app.py puts it behind the operator role

CLAIM_ERRORS = {
    **error(401, "no such code, or it expired, was used or revoked"),
    **error(429, "too many attempts: wait the Retry-After seconds"),
}


def _user(db, caller) -> User:
    user = db.get(User, caller.user_id)
    if user is None:
        raise HTTPException(status_code=401, detail="sign in first")
    return user


@router.post("/api/pairing", response_model=PairingCreated, status_code=201)
def start_pairing(caller: OperatorCaller, request: Request, db: DbSession) -> PairingCreated:
    row, code = create_code(db, _user(db, caller), request.app.state.settings.signing_key)
    return PairingCreated(id=row.id, code=code, expires_at=row.expires_at)


@router.get("/api/pairing/{pairing_id}", response_model=PairingOut, responses=error(404, "no pairing of yours"))
def get_pairing(pairing_id: Hex32Path, caller: OperatorCaller, db: DbSession) -> PairingOut:
    """Whether the headset has used the code yet (the laptop polls this)."""
    row = db.get(PairingCode, pairing_id)
    if row is None or row.user_id != caller.user_id:
        raise HTTPException(status_code=404, detail=f"no pairing {pairing_id!r} of yours")
    return PairingOut(id=row.id, state=pairing_state(row), expires_at=row.expires_at)


@router.delete("/api/pairing/{pairing_id}", status_code=204, responses=error(404, "no pairing of yours"))
def revoke(pairing_id: Hex32Path, caller: OperatorCaller, db: DbSession) -> Response:
    """Ends the code, and signs out the headset that used it."""
    try:
        revoke_pairing(db, _user(db, caller), pairing_id)
    except UnknownPairing as refusal:
        raise HTTPException(status_code=404, detail=str(refusal)) from None
    return Response(status_code=204)


@public.post("/api/auth/pair", response_model=Me, responses=CLAIM_ERRORS)
def claim_code(body: PairingClaim, request: Request, response: Response, db: DbSession) -> Me:
    """The headset's side: the code signs it in as the laptop's user (a session cookie of its own)."""
    auth_limits = limits(request)
    enforce((auth_limits.pairing_per_address, client_address(request)), (auth_limits.pairing_overall, "all"))
    issued = claim(db, body.code, request.app.state.settings.signing_key)
    if issued is None:
        raise HTTPException(status_code=401, detail="no such code, or it expired, was used or revoked")
    set_session_cookies(request, response, issued)
    user = db.get(User, issued.credential.user_id)
    return Me(user=UserOut.of_row(user), csrf_token=issued.credential.csrf_token, kind="headset")
