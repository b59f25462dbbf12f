"""Test vectors of the frames the client sends (see vrdagger.protocol.vectors)."""

from __future__ import annotations

import numpy as np

from vrdagger.protocol import frames


def _hand_joints(offset: float) -> list[list[float]]:
    """A deterministic, non-trivial hand: joint i at (offset + i/100, i/200, 1 - i/400), quaternion ~ identity."""
    joints = []
    for i in range(len(frames.HAND_JOINTS)):
        joints.append([offset + i / 100, i / 200, 1 - i / 400, 1.0, 0.0, 0.0, i / 1000])
    return joints


def _control(name: str, seq: int, time: float, command: frames.Command, argument: int = 0) -> dict:
    return {
        "name": name,
        "type": "CONTROL",
        "fields": {"seq": seq, "time": time, "command": int(command), "argument": argument},
        "hex": frames.encode_control(seq, time, command, argument).hex(),
    }


def client_frame_vectors() -> list[dict]:
    """PING, HAND_FRAME and CONTROL vectors: name, type, the fields a codec encodes from, the bytes in hex."""
    vectors: list[dict] = []

    vectors.append(
        {
            "name": "ping",
            "type": "PING",
            "fields": {"seq": 9, "time": 123.456},
            "hex": frames.encode_ping(9, 123.456).hex(),
        }
    )
    vectors.append(
        {
            "name": "ping_last_seq",
            "type": "PING",
            "fields": {"seq": 0xFFFFFFFF, "time": -1.5},
            "hex": frames.encode_ping(0xFFFFFFFF, -1.5).hex(),
        }
    )

    head = [0.0, 0.1, 1.6, 1.0, 0.0, 0.0, 0.0]
    left, right = _hand_joints(-0.2), _hand_joints(0.2)
    hand = frames.HandFrame(
        seq=42,
        time=10.125,
        left_tracked=True,
        right_tracked=True,
        head_tracked=True,
        input_kind=frames.InputKind.HANDS,
        buttons=0b101,
        head=np.array(head, np.float32),
        left=np.array(left, np.float32),
        right=np.array(right, np.float32),
    )
    vectors.append(
        {
            "name": "hand_frame",
            "type": "HAND_FRAME",
            "fields": {
                "seq": 42,
                "time": 10.125,
                "left_tracked": True,
                "right_tracked": True,
                "head_tracked": True,
                "input_kind": 0,
                "buttons": 5,
                "head": head,
                "left": left,
                "right": right,
            },
            "hex": frames.encode_hand_frame(hand).hex(),
        }
    )

    zeros = [[0.0] * 7] * len(frames.HAND_JOINTS)
    untracked = frames.HandFrame(
        seq=43,
        time=10.25,
        left_tracked=False,
        right_tracked=True,
        head_tracked=True,
        input_kind=frames.InputKind.HANDS,
        head=np.array(head, np.float32),
        right=np.array(right, np.float32),
    )
    vectors.append(
        {
            "name": "hand_frame_left_lost",
            "type": "HAND_FRAME",
            "fields": {
                "seq": 43,
                "time": 10.25,
                "left_tracked": False,
                "right_tracked": True,
                "head_tracked": True,
                "input_kind": 0,
                "buttons": 0,
                "head": head,
                "left": zeros,
                "right": right,
            },
            "hex": frames.encode_hand_frame(untracked).hex(),
        }
    )

    controllers = frames.HandFrame(
        seq=0xFFFFFFFF,
        time=0.0,
        left_tracked=False,
        right_tracked=False,
        head_tracked=True,
        input_kind=frames.InputKind.CONTROLLERS,
        buttons=0b1111,
        head=np.array(head, np.float32),
    )
    vectors.append(
        {
            "name": "hand_frame_controllers_all_buttons",
            "type": "HAND_FRAME",
            "fields": {
                "seq": 0xFFFFFFFF,
                "time": 0.0,
                "left_tracked": False,
                "right_tracked": False,
                "head_tracked": True,
                "input_kind": 1,
                "buttons": 15,
                "head": head,
                "left": zeros,
                "right": zeros,
            },
            "hex": frames.encode_hand_frame(controllers).hex(),
        }
    )

    vectors.append(_control("control_record", 0, 20.5, frames.Command.RECORD))
    vectors.append(_control("control_pause", 1, 21.0, frames.Command.PAUSE))
    vectors.append(_control("control_reset_seed", 2, 22.0, frames.Command.RESET, 12345))
    vectors.append(_control("control_take_over", 3, 23.0, frames.Command.TAKE_OVER))
    vectors.append(_control("control_hand_back", 4, 24.0, frames.Command.HAND_BACK))
    vectors.append(_control("control_discard", 5, 25.0, frames.Command.DISCARD))
    vectors.append(_control("control_calibrate_max_argument", 6, 26.0, frames.Command.CALIBRATE, 0xFFFFFFFF))
    return vectors
