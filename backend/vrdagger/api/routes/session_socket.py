"""WS /ws/sessions/{session_id}: the binary data plane (docs/protocol.md)."""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter, WebSocket
from starlette.concurrency import run_in_threadpool

from vrdagger.api.live_hub import SessionStartError
from vrdagger.data.models import OperatorSession

router = APIRouter()

CLOSE_UNKNOWN_SESSION = 4404
CLOSE_SERVER_FAILURE = 1011  # after an ERROR frame with code 500


def _lookup_scene(database, session_id: str) -> str | None:
    with database.session() as db:
        row = db.get(OperatorSession, session_id)
        return None if row is None else row.scene_id


async def _close_failed(websocket: WebSocket) -> None:
    await websocket.close(code=CLOSE_SERVER_FAILURE, reason="the live session could not start")


@router.websocket("/ws/sessions/{session_id}")
async def session_socket(websocket: WebSocket, session_id: str) -> None:
    await websocket.accept()
    scene_id = await run_in_threadpool(_lookup_scene, websocket.app.state.database, session_id)
    if scene_id is None:
        await websocket.close(code=CLOSE_UNKNOWN_SESSION, reason=f"unknown session {session_id[:64]!r}")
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
