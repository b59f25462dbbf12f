"""The Python codec against the shared byte-exact vectors (the TypeScript suite checks the same file)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vrdagger.protocol import frames
from vrdagger.protocol.vectors import VECTORS_PATH, build_vectors

VECTORS = json.loads(VECTORS_PATH.read_text())["vectors"]


def test_vector_file_is_current():
    assert [v["hex"] for v in build_vectors()] == [v["hex"] for v in VECTORS]


def _encode(vector: dict) -> bytes:
    f = vector["fields"]
    match vector["type"]:
        case "HELLO":
            return frames.encode_hello(f["seq"], f["time"], f["info"])
        case "POSES":
            return frames.encode_poses(f["seq"], f["time"], np.array(f["poses"]))
        case "PONG":
            return frames.encode_pong(f["seq"], f["time"], f["echoed"], f["server_wall_time"])
        case "ERROR":
            return frames.encode_error(f["seq"], f["time"], f["code"], f["message"])
        case "PING":
            return frames.encode_ping(f["seq"], f["time"])
        case "HAND_FRAME":
            return frames.encode_hand_frame(frames.HandFrame(
                seq=f["seq"], time=f["time"], left_tracked=f["left_tracked"], right_tracked=f["right_tracked"],
                head_tracked=f["head_tracked"], input_kind=frames.InputKind(f["input_kind"]),
                buttons=f["buttons"], head=np.array(f["head"], np.float32),
                left=np.array(f["left"], np.float32), right=np.array(f["right"], np.float32)))
    raise AssertionError(vector["type"])


@pytest.mark.parametrize("vector", VECTORS, ids=[v["name"] for v in VECTORS])
def test_encode_matches_vector(vector):
    assert _encode(vector).hex() == vector["hex"]


@pytest.mark.parametrize("vector", VECTORS, ids=[v["name"] for v in VECTORS])
def test_decode_matches_fields(vector):
    data = bytes.fromhex(vector["hex"])
    f = vector["fields"]
    if vector["type"] in ("PING", "HAND_FRAME"):
        header, hand = frames.decode_client_frame(data)
        assert (header.seq, header.time) == (f["seq"], f["time"])
        if hand is not None:
            assert (hand.left_tracked, hand.right_tracked, hand.head_tracked) == (
                f["left_tracked"], f["right_tracked"], f["head_tracked"])
            assert hand.buttons == f["buttons"]
            np.testing.assert_array_equal(hand.left, np.array(f["left"], np.float32))
            np.testing.assert_array_equal(hand.right, np.array(f["right"], np.float32))
            np.testing.assert_array_equal(hand.head, np.array(f["head"], np.float32))
        return
    header, payload = frames.decode_server_frame(data)
    assert (header.seq, header.time, header.type.name) == (f["seq"], f["time"], vector["type"])
    if vector["type"] == "HELLO":
        assert payload == f["info"]
    elif vector["type"] == "POSES":
        np.testing.assert_array_equal(payload, np.array(f["poses"], np.float32))
    elif vector["type"] == "PONG":
        assert payload == (f["echoed"], f["server_wall_time"])
    elif vector["type"] == "ERROR":
        assert payload == (f["code"], f["message"])


def _valid_hand() -> bytearray:
    return bytearray(bytes.fromhex(next(v["hex"] for v in VECTORS if v["name"] == "hand_frame")))


@pytest.mark.parametrize("mutate, code", [
    (lambda b: b[:100], frames.ErrorCode.MALFORMED),
    (lambda b: b[:8], frames.ErrorCode.MALFORMED),
    (lambda b: b + bytes(70_000), frames.ErrorCode.TOO_LARGE),
    (lambda b: bytes([0x00]) + b[1:], frames.ErrorCode.MALFORMED),
    (lambda b: b[:2] + bytes([9]) + b[3:], frames.ErrorCode.UNSUPPORTED_VERSION),
    (lambda b: b[:3] + bytes([0x55]) + b[4:], frames.ErrorCode.UNKNOWN_TYPE),
    (lambda b: b[:3] + bytes([int(frames.FrameType.POSES)]) + b[4:], frames.ErrorCode.UNKNOWN_TYPE),
    (lambda b: b[:60] + np.float32(np.nan).tobytes() + b[64:], frames.ErrorCode.MALFORMED),
    (lambda b: b[:60] + np.float32(np.inf).tobytes() + b[64:], frames.ErrorCode.MALFORMED),
])
def test_bad_client_frames_are_refused_with_a_code(mutate, code):
    with pytest.raises(frames.FrameError) as caught:
        frames.decode_client_frame(bytes(mutate(_valid_hand())))
    assert caught.value.code == code
    assert str(caught.value)
