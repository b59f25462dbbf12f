"""The 16-byte header every frame starts with (magic, version, type, seq, time), and the frame types."""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass

from vrdagger.protocol.frames.errors import ErrorCode, FrameError

MAGIC = b"VD"
VERSION = 1
MAX_FRAME_BYTES = 64 * 1024
HEADER = struct.Struct("<2sBBId")  # magic, version, type, seq, time
HEADER_BYTES = HEADER.size  # 16
POSE_FLOATS = 7  # px, py, pz, qw, qx, qy, qz


class FrameType(enum.IntEnum):
    HELLO = 0x01
    POSES = 0x02
    STATE = 0x03
    PONG = 0x04
    ERROR = 0x7F
    HAND_FRAME = 0x10
    PING = 0x11
    CONTROL = 0x12


@dataclass(frozen=True)
class Header:
    type: FrameType
    seq: int
    time: float
    version: int = VERSION


def encode_header(frame_type: FrameType, seq: int, time: float) -> bytes:
    return HEADER.pack(MAGIC, VERSION, int(frame_type), seq & 0xFFFFFFFF, float(time))


def decode_header(data: bytes) -> Header:
    if len(data) > MAX_FRAME_BYTES:
        raise FrameError(ErrorCode.TOO_LARGE, f"frame of {len(data)} bytes exceeds {MAX_FRAME_BYTES}")
    if len(data) < HEADER_BYTES:
        raise FrameError(ErrorCode.MALFORMED, f"frame of {len(data)} bytes is shorter than the 16-byte header")
    magic, version, frame_type, seq, time = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise FrameError(ErrorCode.MALFORMED, f"bad magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise FrameError(ErrorCode.UNSUPPORTED_VERSION, f"protocol version {version} is not supported (1 is)")
    try:
        kind = FrameType(frame_type)
    except ValueError:
        raise FrameError(ErrorCode.UNKNOWN_TYPE, f"unknown frame type 0x{frame_type:02x}") from None
    if not math.isfinite(time):
        raise FrameError(ErrorCode.MALFORMED, f"{kind.name} header time is not finite")
    return Header(kind, seq, time, version)
