"""The binary data-plane protocol (docs/protocol.md). Imports nothing else of vrdagger."""

from vrdagger.protocol.frames import (  # noqa: F401
    HAND_JOINTS,
    MAX_FRAME_BYTES,
    VERSION,
    FrameError,
    FrameType,
    HandFrame,
    Header,
    decode_client_frame,
    decode_header,
    decode_server_frame,
    encode_error,
    encode_hand_frame,
    encode_hello,
    encode_ping,
    encode_pong,
    encode_poses,
)
