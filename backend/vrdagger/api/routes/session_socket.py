"""WS /ws/sessions/{session_id}: the binary data plane (docs/protocol.md)."""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter, WebSocket
from starlette.concurrency import run_in_threadpool

from vrdagger.api.auth_deps import Caller, identify
from vrdagger.api.live_hub import SessionStartError
from vrdagger.data.models import OperatorSession

router = APIRouter()

CLOSE_UNAUTHENTICATED = 4401  # no live credential on the upgrade, or a cookie sent from another site's page
CLOSE_NOT_YOURS = 4403  # the session belongs to another user
CLOSE_UNKNOWN_SESSION = 4404
CLOSE_SERVER_FAILURE = 1011  # after an ERROR frame with code 500


def _lookup_session(database, session_id: str) -> tuple[str, str | None] | None:
    """The session's scene and owner."""
    with database.session() as db:
        row = db.get(OperatorSession, session_id)
        return None if row is None else (row.scene_id, row.user_id)


def _same_origin(websocket: WebSocket) -> bool:
    """A browser sends cookies on a websocket upgrade that any site's page opens (no CORS there): a cookie only
    counts when the upgrade comes from this server's own page."""
    origin = websocket.headers.get("origin")
    if origin is None:  # not a browser
        return True
    host = websocket.headers.get("host", "")
    return origin.split("://", 1)[-1] == host


def _authenticate(websocket: WebSocket) -> Caller | None:
    caller = identify(websocket)
    if caller is not None and caller.by_cookie and not _same_origin(websocket):
        return None
    return caller


async def _close_failed(websocket: WebSocket) -> None:
    await websocket.close(code=CLOSE_SERVER_FAILURE, reason="the live session could not start")


@router.websocket("/ws/sessions/{session_id}")
async def session_socket(websocket: WebSocket, session_id: str) -> None:
    # authenticated on the upgrade; accepted first anyway, so that the client reads why it is closed
    caller = await run_in_threadpool(_authenticate, websocket)
    found = (
        None if caller is None else await run_in_threadpool(_lookup_session, websocket.app.state.database, session_id)
    )
    await websocket.accept()
    if caller is None:
        await websocket.close(code=CLOSE_UNAUTHENTICATED, reason="sign in first")
        return
    if found is None:
        await websocket.close(code=CLOSE_UNKNOWN_SESSION, reason=f"unknown session {session_id[:64]!r}")
        return
    scene_id, owner_id = found
    if owner_id != caller.user_id:
        await websocket.close(code=CLOSE_NOT_YOURS, reason="this session belongs to another user")
        return
    hub = websocket.app.state.live_hub
    try:
        live, outbox = await hub.attach(session_id, scene_id)
    except SessionStartError as failure:
        await websocket.send_bytes(failure.frame)
        await _close_failed(websocket)
        return

    async def send_loop() -> None:
        while (frame := await outbox.get()) is not None:
            await websocket.send_bytes(frame)
        await _close_failed(websocket)  # the outbox closes only after a worker's ERROR 500

    sender = asyncio.create_task(send_loop())
    try:
        while True:
            try:
                message = await websocket.receive()
            except RuntimeError:  # the send loop closed the socket (a server failure)
                break
            if message["type"] == "websocket.disconnect":
                break
            payload = message.get("bytes")
            await hub.send(live, payload if payload is not None else (message.get("text") or ""))
    finally:
        sender.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await sender
        hub.detach(live, outbox)
