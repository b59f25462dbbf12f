"""The bus envelope: how a client message travels from the socket side to the actor.

    kind (1 byte) | original length (u32) | payload (truncated to MAX_FRAME_BYTES + 1)

The length survives the truncation, so an oversized frame still gets its TOO_LARGE error from the actor.
"""

from __future__ import annotations

import struct

from vrdagger.protocol import frames

ENVELOPE = struct.Struct("<cI")  # kind, original byte length; then the (possibly truncated) payload
KIND_BINARY = b"B"  # a binary websocket message (a client frame)
KIND_TEXT = b"T"  # a text websocket message (not part of the protocol: answered with an ERROR)
KIND_HELLO = b"H"  # a socket opened: answer with HELLO
KIND_STOP = b"Q"  # the actor's last message: the session ends


def envelope(kind: bytes, payload: bytes = b"") -> bytes:
    """Wrap a client message for the bus; oversized payloads travel truncated (the length says how big)."""
    return ENVELOPE.pack(kind, len(payload)) + payload[: frames.MAX_FRAME_BYTES + 1]


def stop_message() -> bytes:
    return envelope(KIND_STOP)
