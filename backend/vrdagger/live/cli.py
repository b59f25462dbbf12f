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
    rate_hz: float | None = typer.Option(
        None, "--rate", help="hand frames per second (default: the stream file's own rate_hz, else 90)"
    ),
    record: bool = typer.Option(False, "--record", help="hold the RECORD button: record an episode"),
    token: str | None = typer.Option(
        None, "--token", envvar="VRDAGGER_TOKEN", help="bearer token (POST /api/auth/tokens) to sign in with"
    ),
) -> None:
    """Stream hand frames over the websocket; print a JSON summary (round trip, alignment, recording)."""
    from vrdagger.live.client import ServerLost, StreamSourceError, load_stream_file
    from vrdagger.live.client import stream as run_stream

    def fail(message: str) -> NoReturn:
        typer.echo(f"error: {message}", err=True)
        raise typer.Exit(code=1)

    if not url.startswith(("ws://", "wss://")):
        fail(f"url must start with ws:// or wss://, got {url!r}")
    if seconds <= 0 or (rate_hz is not None and rate_hz <= 0):
        fail("--seconds and --rate must be positive")
    if stream != "expert":
        try:
            load_stream_file(stream)
        except StreamSourceError as exc:
            fail(str(exc))
    try:
        from vrdagger.protocol.frames import Button

        buttons = int(Button.RECORD) if record else 0
        summary = asyncio.run(run_stream(url, stream, seconds, rate_hz, buttons=buttons, token=token))
    except ServerLost as exc:
        fail(f"{url}: {exc}")
    except (OSError, StreamSourceError) as exc:
        fail(f"cannot stream to {url}: {exc}")
    except Exception as exc:  # noqa: BLE001 - websockets raises several types for a refused/closed socket
        fail(f"cannot stream to {url}: {type(exc).__name__}: {exc}")
    typer.echo(json.dumps(summary, indent=1))
