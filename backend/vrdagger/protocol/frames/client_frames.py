"""Client -> server frames: HAND_FRAME (the operator's hands and head, buttons), CONTROL (commands), PING."""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass, field

import numpy as np

from vrdagger.protocol.frames.errors import ErrorCode, FrameError, expect_size, malformed
from vrdagger.protocol.frames.header import HEADER_BYTES, POSE_FLOATS, FrameType, Header, decode_header, encode_header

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
HAND_PREFIX = struct.Struct("<BBHI")  # tracked, input, reserved, buttons
HAND_FRAME_BYTES = HEADER_BYTES + HAND_PREFIX.size + 4 * POSE_FLOATS * (1 + 2 * len(HAND_JOINTS))
CONTROL_BODY = struct.Struct("<BBHI")  # command, reserved, reserved, argument
CONTROL_FRAME_BYTES = HEADER_BYTES + CONTROL_BODY.size  # 24


class Button(enum.IntFlag):
    """HAND_FRAME `buttons` bits (controllers or the page's on-screen buttons); presses act on the rising edge."""

    RECORD = 1
    PAUSE = 2
    RESET = 4
    TAKEOVER = 8


class InputKind(enum.IntEnum):
    HANDS = 0
    CONTROLLERS = 1
    NONE = 2


class Command(enum.IntEnum):
    RECORD = 1  # start (or resume) recording
    PAUSE = 2  # stop recording
    RESET = 3  # end the episode and start a new one (argument: seed)
    TAKE_OVER = 4  # intervention: the operator takes control
    HAND_BACK = 5  # intervention: control back to the policy
    DISCARD = 6  # drop the episode being recorded
    CALIBRATE = 7  # measure the operator's hand from the next tracked frames (open, flat hand)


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


@dataclass
class ControlFrame:
    seq: int
    time: float
    command: Command
    argument: int = 0


def encode_ping(seq: int, client_time: float) -> bytes:
    return encode_header(FrameType.PING, seq, client_time)


def encode_hand_frame(frame: HandFrame) -> bytes:
    tracked = (frame.left_tracked << 0) | (frame.right_tracked << 1) | (frame.head_tracked << 2)
    prefix = HAND_PREFIX.pack(tracked, int(frame.input_kind), 0, frame.buttons & 0xFFFFFFFF)
    poses = np.concatenate([np.reshape(frame.head, (1, POSE_FLOATS)), frame.left, frame.right]).astype("<f4")
    return encode_header(FrameType.HAND_FRAME, frame.seq, frame.time) + prefix + poses.tobytes()


def encode_control(seq: int, client_time: float, command: int, argument: int = 0) -> bytes:
    return encode_header(FrameType.CONTROL, seq, client_time) + CONTROL_BODY.pack(
        int(command), 0, 0, argument & 0xFFFFFFFF
    )


def decode_client_frame(data: bytes) -> tuple[Header, HandFrame | ControlFrame | None]:
    """Decode a client frame: HAND_FRAME -> HandFrame, CONTROL -> ControlFrame, PING -> None. Raises FrameError
    with the code to answer (same checks as the TypeScript `decodeClientFrame`)."""
    header = decode_header(data)
    if header.type == FrameType.PING:
        expect_size("PING", len(data), HEADER_BYTES)
        return header, None
    if header.type == FrameType.CONTROL:
        expect_size("CONTROL", len(data), CONTROL_FRAME_BYTES)
        command, _r1, _r2, argument = CONTROL_BODY.unpack_from(data, HEADER_BYTES)
        if command not in Command._value2member_map_:
            raise malformed(f"unknown CONTROL command {command}")
        return header, ControlFrame(header.seq, header.time, Command(command), argument)
    if header.type != FrameType.HAND_FRAME:
        raise FrameError(ErrorCode.UNKNOWN_TYPE, f"{header.type.name} is not a client frame")
    expect_size("HAND_FRAME", len(data), HAND_FRAME_BYTES)
    tracked, input_kind, _reserved, buttons = HAND_PREFIX.unpack_from(data, HEADER_BYTES)
    if input_kind not in InputKind._value2member_map_:
        raise malformed(f"unknown input kind {input_kind}")
    poses = np.frombuffer(data, "<f4", offset=HEADER_BYTES + HAND_PREFIX.size).reshape(-1, POSE_FLOATS).copy()
    if not np.isfinite(poses).all():
        raise malformed("HAND_FRAME holds NaN or infinite values")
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
