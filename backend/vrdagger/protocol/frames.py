"""Encode and decode data-plane frames, version 1. The layout is specified in docs/protocol.md.

Every function here is pure: bytes in, typed values out (or the reverse), so the TypeScript codec can be
checked against the same test vectors byte for byte.
"""

from __future__ import annotations

import enum
import json
import struct
from dataclasses import dataclass, field

import numpy as np

MAGIC = b"VD"
VERSION = 1
MAX_FRAME_BYTES = 64 * 1024
HEADER = struct.Struct("<2sBBId")  # magic, version, type, seq, time
HEADER_BYTES = HEADER.size  # 16

HAND_JOINTS = (
    "wrist",
    "thumb-metacarpal", "thumb-phalanx-proximal", "thumb-phalanx-distal", "thumb-tip",
    "index-finger-metacarpal", "index-finger-phalanx-proximal", "index-finger-phalanx-intermediate",
    "index-finger-phalanx-distal", "index-finger-tip",
    "middle-finger-metacarpal", "middle-finger-phalanx-proximal", "middle-finger-phalanx-intermediate",
    "middle-finger-phalanx-distal", "middle-finger-tip",
    "ring-finger-metacarpal", "ring-finger-phalanx-proximal", "ring-finger-phalanx-intermediate",
    "ring-finger-phalanx-distal", "ring-finger-tip",
    "pinky-finger-metacarpal", "pinky-finger-phalanx-proximal", "pinky-finger-phalanx-intermediate",
    "pinky-finger-phalanx-distal", "pinky-finger-tip",
)
POSE_FLOATS = 7  # px, py, pz, qw, qx, qy, qz
HAND_PREFIX = struct.Struct("<BBHI")  # tracked, input, reserved, buttons
HAND_FRAME_BYTES = HEADER_BYTES + HAND_PREFIX.size + 4 * POSE_FLOATS * (1 + 2 * len(HAND_JOINTS))


class FrameType(enum.IntEnum):
    HELLO = 0x01
    POSES = 0x02
    PONG = 0x04
    ERROR = 0x7F
    HAND_FRAME = 0x10
    PING = 0x11


class ErrorCode(enum.IntEnum):
    MALFORMED = 400
    TOO_LARGE = 413
    UNKNOWN_TYPE = 415
    UNSUPPORTED_VERSION = 426


class FrameError(ValueError):
    """A frame that cannot be decoded; `code` is the ERROR frame code to answer with."""

    def __init__(self, code: ErrorCode, message: str):
        super().__init__(message)
        self.code = code


class InputKind(enum.IntEnum):
    HANDS = 0
    CONTROLLERS = 1
    NONE = 2


@dataclass(frozen=True)
class Header:
    type: FrameType
    seq: int
    time: float
    version: int = VERSION


@dataclass
class HandFrame:
    """One XR frame of operator input, MuJoCo world frame. Arrays are float32, poses (px,py,pz,qw,qx,qy,qz)."""

    seq: int
    time: float
    left_tracked: bool
    right_tracked: bool
    head_tracked: bool
    input_kind: InputKind = InputKind.HANDS
    buttons: int = 0
    head: np.ndarray = field(default_factory=lambda: _identity_poses(1)[0])
    left: np.ndarray = field(default_factory=lambda: np.zeros((len(HAND_JOINTS), POSE_FLOATS), np.float32))
    right: np.ndarray = field(default_factory=lambda: np.zeros((len(HAND_JOINTS), POSE_FLOATS), np.float32))


def _identity_poses(n: int) -> np.ndarray:
    poses = np.zeros((n, POSE_FLOATS), np.float32)
    poses[:, 3] = 1.0
    return poses


def _header(frame_type: FrameType, seq: int, time: float) -> bytes:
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
    return Header(kind, seq, time, version)


# ---- server -> client ---------------------------------------------------------------------------------------

def encode_hello(seq: int, time: float, info: dict) -> bytes:
    return _header(FrameType.HELLO, seq, time) + json.dumps(info, separators=(",", ":")).encode()


def encode_poses(seq: int, time: float, poses: np.ndarray) -> bytes:
    poses = np.ascontiguousarray(poses, dtype="<f4").reshape(-1, POSE_FLOATS)
    return _header(FrameType.POSES, seq, time) + struct.pack("<HH", len(poses), 0) + poses.tobytes()


def encode_pong(seq: int, time: float, echoed_client_time: float, server_wall_time: float) -> bytes:
    return _header(FrameType.PONG, seq, time) + struct.pack("<dd", echoed_client_time, server_wall_time)


def encode_error(seq: int, time: float, code: int, message: str) -> bytes:
    text = message.encode()[:1024]
    return _header(FrameType.ERROR, seq, time) + struct.pack("<HH", int(code), len(text)) + text


def decode_server_frame(data: bytes) -> tuple[Header, object]:
    """Decode a server frame: HELLO -> dict, POSES -> (n, 7) array, PONG -> (echoed, wall), ERROR -> (code, msg)."""
    header = decode_header(data)
    body = data[HEADER_BYTES:]
    if header.type == FrameType.HELLO:
        return header, json.loads(body.decode())
    if header.type == FrameType.POSES:
        n, _flags = struct.unpack_from("<HH", body)
        return header, np.frombuffer(body, "<f4", n * POSE_FLOATS, 4).reshape(n, POSE_FLOATS)
    if header.type == FrameType.PONG:
        return header, struct.unpack_from("<dd", body)
    if header.type == FrameType.ERROR:
        code, length = struct.unpack_from("<HH", body)
        return header, (code, body[4 : 4 + length].decode())
    raise FrameError(ErrorCode.UNKNOWN_TYPE, f"0x{int(header.type):02x} is not a server frame")


# ---- client -> server ---------------------------------------------------------------------------------------

def encode_ping(seq: int, client_time: float) -> bytes:
    return _header(FrameType.PING, seq, client_time)


def encode_hand_frame(frame: HandFrame) -> bytes:
    tracked = (frame.left_tracked << 0) | (frame.right_tracked << 1) | (frame.head_tracked << 2)
    prefix = HAND_PREFIX.pack(tracked, int(frame.input_kind), 0, frame.buttons & 0xFFFFFFFF)
    poses = np.concatenate(
        [np.reshape(frame.head, (1, POSE_FLOATS)), frame.left, frame.right]
    ).astype("<f4")
    return _header(FrameType.HAND_FRAME, frame.seq, frame.time) + prefix + poses.tobytes()


def decode_client_frame(data: bytes) -> tuple[Header, HandFrame | None]:
    """Decode a client frame; raises FrameError with the code to answer. PING gives (header, None)."""
    header = decode_header(data)
    if header.type == FrameType.PING:
        if len(data) != HEADER_BYTES:
            raise FrameError(ErrorCode.MALFORMED, f"PING must be {HEADER_BYTES} bytes, got {len(data)}")
        return header, None
    if header.type != FrameType.HAND_FRAME:
        raise FrameError(ErrorCode.UNKNOWN_TYPE, f"0x{int(header.type):02x} is not a client frame")
    if len(data) != HAND_FRAME_BYTES:
        raise FrameError(ErrorCode.MALFORMED, f"HAND_FRAME must be {HAND_FRAME_BYTES} bytes, got {len(data)}")
    tracked, input_kind, _reserved, buttons = HAND_PREFIX.unpack_from(data, HEADER_BYTES)
    if input_kind not in InputKind._value2member_map_:
        raise FrameError(ErrorCode.MALFORMED, f"unknown input kind {input_kind}")
    poses = np.frombuffer(data, "<f4", offset=HEADER_BYTES + HAND_PREFIX.size).reshape(-1, POSE_FLOATS)
    if not np.isfinite(poses).all() or not np.isfinite(header.time):
        raise FrameError(ErrorCode.MALFORMED, "HAND_FRAME holds NaN or infinite values")
    n = len(HAND_JOINTS)
    frame = HandFrame(
        seq=header.seq,
        time=header.time,
        left_tracked=bool(tracked & 1),
        right_tracked=bool(tracked & 2),
        head_tracked=bool(tracked & 4),
        input_kind=InputKind(input_kind),
        buttons=buttons,
        head=poses[0].copy(),
        left=poses[1 : 1 + n].copy(),
        right=poses[1 + n : 1 + 2 * n].copy(),
    )
    return header, frame
