"""Encode and decode data-plane frames, version 1. The layout is specified in docs/protocol.md.

Every function here is pure: bytes in, typed values out (or the reverse), so the TypeScript codec can be
checked against the same test vectors byte for byte.
"""

from __future__ import annotations

import enum
import json
import math
import struct
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

MAGIC = b"VD"
VERSION = 1
MAX_FRAME_BYTES = 64 * 1024
MAX_ERROR_MESSAGE_BYTES = 1024
HEADER = struct.Struct("<2sBBId")  # magic, version, type, seq, time
HEADER_BYTES = HEADER.size  # 16

HAND_JOINTS = (
    "wrist",
    "thumb-metacarpal",
    "thumb-phalanx-proximal",
    "thumb-phalanx-distal",
    "thumb-tip",
    "index-finger-metacarpal",
    "index-finger-phalanx-proximal",
    "index-finger-phalanx-intermediate",
    "index-finger-phalanx-distal",
    "index-finger-tip",
    "middle-finger-metacarpal",
    "middle-finger-phalanx-proximal",
    "middle-finger-phalanx-intermediate",
    "middle-finger-phalanx-distal",
    "middle-finger-tip",
    "ring-finger-metacarpal",
    "ring-finger-phalanx-proximal",
    "ring-finger-phalanx-intermediate",
    "ring-finger-phalanx-distal",
    "ring-finger-tip",
    "pinky-finger-metacarpal",
    "pinky-finger-phalanx-proximal",
    "pinky-finger-phalanx-intermediate",
    "pinky-finger-phalanx-distal",
    "pinky-finger-tip",
)
POSE_FLOATS = 7  # px, py, pz, qw, qx, qy, qz
HAND_PREFIX = struct.Struct("<BBHI")  # tracked, input, reserved, buttons
HAND_FRAME_BYTES = HEADER_BYTES + HAND_PREFIX.size + 4 * POSE_FLOATS * (1 + 2 * len(HAND_JOINTS))


class FrameType(enum.IntEnum):
    HELLO = 0x01
    POSES = 0x02
    STATE = 0x03
    PONG = 0x04
    ERROR = 0x7F
    HAND_FRAME = 0x10
    PING = 0x11
    CONTROL = 0x12


STATE_PREFIX = struct.Struct("<IfffBBBBII")  # ack, error, tau, latency_ms, flags, mode, phase, n, errors, recorded
STATE_PREFIX_BYTES = HEADER_BYTES + STATE_PREFIX.size  # 44, then n x f32 haptics
NO_ACK = 0xFFFFFFFF  # STATE.ack before the first applied HAND_FRAME
CONTROL_BODY = struct.Struct("<BBHI")  # command, reserved, reserved, argument
CONTROL_FRAME_BYTES = HEADER_BYTES + CONTROL_BODY.size  # 24
PONG_FRAME_BYTES = HEADER_BYTES + 16


class Button(enum.IntFlag):
    """HAND_FRAME `buttons` bits (controllers or the page's on-screen buttons); presses act on the rising edge."""

    RECORD = 1
    PAUSE = 2
    RESET = 4
    TAKEOVER = 8


class StateFlag(enum.IntFlag):
    ALIGNED = 1  # alignment error <= tau (green)
    RECORDING = 2  # this step is being recorded
    TRACKING = 4  # the driving hand is tracked and plausible
    HOLDING = 8  # tracking lost: the last pose is held
    OPERATOR = 16  # the operator (not the policy) is in control
    DONE = 32  # the episode has ended (success or time limit)
    SUCCESS = 64  # the task has succeeded


STATE_FLAG_MASK = 0x7F  # bit 7 is reserved (0)


class Mode(enum.IntEnum):
    TELEOP = 0
    INTERVENTION = 1
    TAKEOVER = 2


class Phase(enum.IntEnum):
    IDLE = 0  # waiting for the operator (not recording)
    ALIGNING = 1  # takeover: the operator aligns to the ghost hand; the robot holds
    ACTIVE = 2
    DONE = 3


class Command(enum.IntEnum):
    RECORD = 1  # start (or resume) recording
    PAUSE = 2  # stop recording
    RESET = 3  # end the episode and start a new one (argument: seed)
    TAKE_OVER = 4  # intervention: the operator takes control
    HAND_BACK = 5  # intervention: control back to the policy
    DISCARD = 6  # drop the episode being recorded
    CALIBRATE = 7  # measure the operator's hand from the next tracked frames (open, flat hand)


class ErrorCode(enum.IntEnum):
    MALFORMED = 400
    TOO_LARGE = 413
    UNKNOWN_TYPE = 415
    UNSUPPORTED_VERSION = 426
    SERVER_FAILURE = 500  # the server could not start (or run) the session; the socket then closes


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
    if not math.isfinite(time):
        raise FrameError(ErrorCode.MALFORMED, f"{kind.name} header time is not finite")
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
    text = message.encode()
    if len(text) > MAX_ERROR_MESSAGE_BYTES:  # cut on a character boundary (the TypeScript encoder does the same)
        text = text[:MAX_ERROR_MESSAGE_BYTES].decode("utf-8", "ignore").encode()
    return _header(FrameType.ERROR, seq, time) + struct.pack("<HH", int(code), len(text)) + text


@dataclass
class StateFrame:
    """The session's state, sent after each control step (see docs/protocol.md, STATE)."""

    ack: int  # seq of the last HAND_FRAME applied (0xFFFFFFFF before the first)
    alignment_error: float  # metres, NaN while tracking is lost
    tau: float
    latency_ms: float  # server-side age of the applied hand frame when the step's state was sent
    flags: int
    mode: Mode
    phase: Phase
    errors: int  # bad client frames answered with ERROR, this session
    recorded: int  # steps recorded in the current episode
    haptics: np.ndarray = field(default_factory=lambda: np.zeros(0, np.float32))  # per finger, [0, 1]


@dataclass
class ControlFrame:
    seq: int
    time: float
    command: Command
    argument: int = 0


def encode_state(seq: int, time: float, state: StateFrame) -> bytes:
    """STATE: NaN alignment error / latency mean "none" (tracking lost, no hand frame yet); haptics <= 255."""
    haptics = np.ascontiguousarray(state.haptics, dtype="<f4").reshape(-1)
    if len(haptics) > 0xFF:
        raise ValueError(f"{len(haptics)} haptic channels do not fit a u8")
    return (
        _header(FrameType.STATE, seq, time)
        + STATE_PREFIX.pack(
            state.ack & 0xFFFFFFFF,
            state.alignment_error,
            state.tau,
            state.latency_ms,
            int(state.flags) & STATE_FLAG_MASK,
            int(state.mode),
            int(state.phase),
            len(haptics),
            state.errors & 0xFFFFFFFF,
            state.recorded & 0xFFFFFFFF,
        )
        + haptics.tobytes()
    )


def encode_control(seq: int, client_time: float, command: int, argument: int = 0) -> bytes:
    return _header(FrameType.CONTROL, seq, client_time) + CONTROL_BODY.pack(int(command), 0, 0, argument & 0xFFFFFFFF)


def _malformed(message: str) -> FrameError:
    return FrameError(ErrorCode.MALFORMED, message)


def _expect_size(kind: str, actual: int, expected: int) -> None:
    if actual != expected:
        raise _malformed(f"{kind} must be {expected} bytes, got {actual}")


def _not_nan_or_finite(value: float) -> bool:
    """NaN (meaning "none") or a finite number; infinities are refused."""
    return math.isnan(value) or math.isfinite(value)


def decode_state_body(data: bytes) -> StateFrame:
    size = len(data)
    if size < STATE_PREFIX_BYTES:
        raise _malformed(f"STATE of {size} bytes is shorter than its {STATE_PREFIX_BYTES}-byte prefix")
    ack, err, tau, lat, flags, mode, phase, n, errors, recorded = STATE_PREFIX.unpack_from(data, HEADER_BYTES)
    _expect_size("STATE", size, STATE_PREFIX_BYTES + 4 * n)
    if mode not in Mode._value2member_map_:
        raise _malformed(f"unknown STATE mode {mode}")
    if phase not in Phase._value2member_map_:
        raise _malformed(f"unknown STATE phase {phase}")
    if flags & ~STATE_FLAG_MASK:
        raise _malformed(f"STATE flags 0x{flags:02x} set the reserved bit 7")
    if not math.isfinite(tau) or not _not_nan_or_finite(err) or not _not_nan_or_finite(lat):
        raise _malformed("STATE holds infinite values (NaN is allowed only in alignment_error and latency_ms)")
    haptics = np.frombuffer(data, "<f4", n, STATE_PREFIX_BYTES).copy()
    if not np.isfinite(haptics).all():
        raise _malformed("STATE haptics hold NaN or infinite values")
    return StateFrame(ack, err, tau, lat, flags, Mode(mode), Phase(phase), errors, recorded, haptics)


class PongBody(NamedTuple):
    """A PONG's body: a plain `(echoed, wall)` tuple with names."""

    echoed_client_time: float
    server_wall_time: float


class ErrorBody(NamedTuple):
    """An ERROR's body: a plain `(code, message)` tuple with names."""

    code: int
    message: str


# what `decode_server_frame` returns after the header, by frame type (narrow it with isinstance)
ServerPayload = dict[str, Any] | np.ndarray | StateFrame | PongBody | ErrorBody


def decode_server_frame(data: bytes) -> tuple[Header, ServerPayload]:
    """Decode a server frame: HELLO -> dict, POSES -> (n, 7) array, STATE -> StateFrame, PONG -> PongBody
    (echoed, wall), ERROR -> ErrorBody (code, msg). Raises FrameError (same checks as the TypeScript
    `decodeServerFrame`)."""
    header = decode_header(data)
    size = len(data)
    body = data[HEADER_BYTES:]
    kind = header.type.name
    if header.type == FrameType.HELLO:
        try:
            info = json.loads(body.decode())
        except UnicodeDecodeError:
            raise _malformed("HELLO payload is not valid UTF-8") from None
        except ValueError:
            raise _malformed("HELLO payload is not valid JSON") from None
        if not isinstance(info, dict):
            raise _malformed("HELLO payload is not an object")
        bodies = info.get("bodies")
        if not isinstance(bodies, list) or not all(isinstance(b, str) for b in bodies):
            raise _malformed('HELLO "bodies" is not a list of names')
        return header, info
    if header.type == FrameType.POSES:
        if size < HEADER_BYTES + 4:
            raise _malformed(f"POSES of {size} bytes is shorter than its {HEADER_BYTES + 4}-byte prefix")
        n, _flags = struct.unpack_from("<HH", body)
        _expect_size(kind, size, HEADER_BYTES + 4 + 4 * POSE_FLOATS * n)
        poses = np.frombuffer(body, "<f4", n * POSE_FLOATS, 4).reshape(n, POSE_FLOATS)
        if not np.isfinite(poses).all():
            raise _malformed("POSES holds NaN or infinite values")
        return header, poses
    if header.type == FrameType.PONG:
        _expect_size(kind, size, PONG_FRAME_BYTES)
        return header, PongBody(*struct.unpack_from("<dd", body))
    if header.type == FrameType.STATE:
        return header, decode_state_body(data)
    if header.type == FrameType.ERROR:
        if size < HEADER_BYTES + 4:
            raise _malformed(f"ERROR of {size} bytes is shorter than its {HEADER_BYTES + 4}-byte prefix")
        code, length = struct.unpack_from("<HH", body)
        _expect_size(kind, size, HEADER_BYTES + 4 + length)
        try:
            return header, ErrorBody(code, body[4 : 4 + length].decode())
        except UnicodeDecodeError:
            raise _malformed("ERROR payload is not valid UTF-8") from None
    raise FrameError(ErrorCode.UNKNOWN_TYPE, f"{kind} is not a server frame")


# ---- client -> server ---------------------------------------------------------------------------------------


def encode_ping(seq: int, client_time: float) -> bytes:
    return _header(FrameType.PING, seq, client_time)


def encode_hand_frame(frame: HandFrame) -> bytes:
    tracked = (frame.left_tracked << 0) | (frame.right_tracked << 1) | (frame.head_tracked << 2)
    prefix = HAND_PREFIX.pack(tracked, int(frame.input_kind), 0, frame.buttons & 0xFFFFFFFF)
    poses = np.concatenate([np.reshape(frame.head, (1, POSE_FLOATS)), frame.left, frame.right]).astype("<f4")
    return _header(FrameType.HAND_FRAME, frame.seq, frame.time) + prefix + poses.tobytes()


def decode_client_frame(data: bytes) -> tuple[Header, HandFrame | ControlFrame | None]:
    """Decode a client frame: HAND_FRAME -> HandFrame, CONTROL -> ControlFrame, PING -> None. Raises FrameError
    with the code to answer (same checks as the TypeScript `decodeClientFrame`)."""
    header = decode_header(data)
    if header.type == FrameType.PING:
        _expect_size("PING", len(data), HEADER_BYTES)
        return header, None
    if header.type == FrameType.CONTROL:
        _expect_size("CONTROL", len(data), CONTROL_FRAME_BYTES)
        command, _r1, _r2, argument = CONTROL_BODY.unpack_from(data, HEADER_BYTES)
        if command not in Command._value2member_map_:
            raise _malformed(f"unknown CONTROL command {command}")
        return header, ControlFrame(header.seq, header.time, Command(command), argument)
    if header.type != FrameType.HAND_FRAME:
        raise FrameError(ErrorCode.UNKNOWN_TYPE, f"{header.type.name} is not a client frame")
    _expect_size("HAND_FRAME", len(data), HAND_FRAME_BYTES)
    tracked, input_kind, _reserved, buttons = HAND_PREFIX.unpack_from(data, HEADER_BYTES)
    if input_kind not in InputKind._value2member_map_:
        raise _malformed(f"unknown input kind {input_kind}")
    poses = np.frombuffer(data, "<f4", offset=HEADER_BYTES + HAND_PREFIX.size).reshape(-1, POSE_FLOATS).copy()
    if not np.isfinite(poses).all():
        raise _malformed("HAND_FRAME holds NaN or infinite values")
    n = len(HAND_JOINTS)
    frame = HandFrame(
        seq=header.seq,
        time=header.time,
        left_tracked=bool(tracked & 1),
        right_tracked=bool(tracked & 2),
        head_tracked=bool(tracked & 4),
        input_kind=InputKind(input_kind),
        buttons=buttons,
        head=poses[0],
        left=poses[1 : 1 + n],
        right=poses[1 + n : 1 + 2 * n],
    )
    return header, frame
