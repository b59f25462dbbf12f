"""Byte-exact test vectors shared by the Python and TypeScript codecs.

`python -m vrdagger.protocol.vectors` rewrites docs/protocol-vectors.json. Both test suites only *compare*
against that file, so a change to either codec that alters a byte fails a test until the file is regenerated
on purpose.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from vrdagger.protocol import frames

VECTORS_PATH = Path(__file__).resolve().parents[3] / "docs" / "protocol-vectors.json"


def _hand_joints(offset: float) -> list[list[float]]:
    """A deterministic, non-trivial hand: joint i at (offset + i/100, i/200, 1 - i/400), quaternion ~ identity."""
    joints = []
    for i in range(len(frames.HAND_JOINTS)):
        joints.append([offset + i / 100, i / 200, 1 - i / 400, 1.0, 0.0, 0.0, i / 1000])
    return joints


def build_vectors() -> list[dict]:
    """Each vector: name, type, the fields a codec encodes from, and the expected bytes in hex."""
    vectors: list[dict] = []

    hello = {"protocol": 1, "session_id": "s-1", "scene_id": "tabletop", "bodies": ["world", "hand"], "rate_hz": 60}
    vectors.append({"name": "hello", "type": "HELLO", "fields": {"seq": 0, "time": 0.0, "info": hello},
                    "hex": frames.encode_hello(0, 0.0, hello).hex()})

    poses = [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.25, -0.5, 1.125, 0.5, 0.5, 0.5, 0.5]]
    vectors.append({"name": "poses", "type": "POSES", "fields": {"seq": 7, "time": 1.5, "poses": poses},
                    "hex": frames.encode_poses(7, 1.5, np.array(poses)).hex()})

    vectors.append({"name": "pong", "type": "PONG",
                    "fields": {"seq": 3, "time": 2.0, "echoed": 12.25, "server_wall_time": 1700000000.5},
                    "hex": frames.encode_pong(3, 2.0, 12.25, 1700000000.5).hex()})

    vectors.append({"name": "error", "type": "ERROR",
                    "fields": {"seq": 4, "time": 0.5, "code": 400, "message": "HAND_FRAME must be 1452 bytes"},
                    "hex": frames.encode_error(4, 0.5, 400, "HAND_FRAME must be 1452 bytes").hex()})

    vectors.append({"name": "ping", "type": "PING", "fields": {"seq": 9, "time": 123.456},
                    "hex": frames.encode_ping(9, 123.456).hex()})

    head = [0.0, 0.1, 1.6, 1.0, 0.0, 0.0, 0.0]
    left, right = _hand_joints(-0.2), _hand_joints(0.2)
    hand = frames.HandFrame(seq=42, time=10.125, left_tracked=True, right_tracked=True, head_tracked=True,
                            input_kind=frames.InputKind.HANDS, buttons=0b101,
                            head=np.array(head, np.float32), left=np.array(left, np.float32),
                            right=np.array(right, np.float32))
    vectors.append({"name": "hand_frame", "type": "HAND_FRAME",
                    "fields": {"seq": 42, "time": 10.125, "left_tracked": True, "right_tracked": True,
                               "head_tracked": True, "input_kind": 0, "buttons": 5,
                               "head": head, "left": left, "right": right},
                    "hex": frames.encode_hand_frame(hand).hex()})

    untracked = frames.HandFrame(seq=43, time=10.25, left_tracked=False, right_tracked=True, head_tracked=True,
                                 input_kind=frames.InputKind.HANDS, head=np.array(head, np.float32),
                                 right=np.array(right, np.float32))
    vectors.append({"name": "hand_frame_left_lost", "type": "HAND_FRAME",
                    "fields": {"seq": 43, "time": 10.25, "left_tracked": False, "right_tracked": True,
                               "head_tracked": True, "input_kind": 0, "buttons": 0, "head": head,
                               "left": [[0.0] * 7] * len(frames.HAND_JOINTS), "right": right},
                    "hex": frames.encode_hand_frame(untracked).hex()})
    return vectors


def main() -> None:
    VECTORS_PATH.write_text(json.dumps({"protocol": frames.VERSION, "vectors": build_vectors()}, indent=1) + "\n")
    print(f"wrote {len(build_vectors())} vectors to {VECTORS_PATH}", file=sys.stderr)


if __name__ == "__main__":
    main()
