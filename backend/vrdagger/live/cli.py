"""`vrdagger client`: stream synthetic (or recorded) hand frames into a live session, like a headset."""

from __future__ import annotations

import asyncio
import json
from typing import NoReturn

import typer


def client(
    url: str = typer.Argument(..., help="session websocket, e.g. ws://127.0.0.1:8000/ws/sessions/<id>"),
    stream: str = typer.Option("expert", "--stream", help="'expert' or a .npz/.json file of (N, 25, 7) joints"),
    seconds: float = typer.Option(5.0, help="how long to stream"),
    rate_hz: float = typer.Option(90.0, "--rate", help="hand frames per second"),
) -> None:
    """Stream hand frames over the websocket; print a JSON summary (round trip, alignment, recording)."""
    from vrdagger.live.client import StreamSourceError, load_stream_file
    from vrdagger.live.client import stream as run_stream

    def fail(message: str) -> NoReturn:
        typer.echo(f"error: {message}", err=True)
        raise typer.Exit(code=1)

    if not url.startswith(("ws://", "wss://")):
        fail(f"url must start with ws:// or wss://, got {url!r}")
    if seconds <= 0 or rate_hz <= 0:
        fail("--seconds and --rate must be positive")
    if stream != "expert":
        try:
            load_stream_file(stream)
        except StreamSourceError as exc:
            fail(str(exc))
    try:
        summary = asyncio.run(run_stream(url, stream, seconds, rate_hz))
    except (OSError, StreamSourceError) as exc:
        fail(f"cannot stream to {url}: {exc}")
    except Exception as exc:  # noqa: BLE001 - websockets raises several types for a refused/closed socket
        fail(f"cannot stream to {url}: {type(exc).__name__}: {exc}")
    typer.echo(json.dumps(summary, indent=1))
