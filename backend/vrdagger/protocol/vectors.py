"""Byte-exact test vectors shared by the Python and TypeScript codecs.

`python -m vrdagger.protocol.vectors` rewrites docs/protocol-vectors.json. Both test suites only *compare*
against that file, so a change to either codec that alters a byte fails a test until the file is regenerated
on purpose. The file holds

* `enums`: every code and flag value (frame types, error codes, input kinds, buttons, STATE flags, modes,
  phases, CONTROL commands), so both codecs' constants are checked against one table;
* `vectors`: valid frames, `fields` (what an encoder takes; JSON `null` stands for NaN) and `hex` (the bytes);
  each suite encodes the fields and must produce the bytes, and decodes the bytes and must get the fields;
* `invalid`: malformed frames with the error code both decoders must refuse them with (`decoder` says which
  side decodes it: `client` frames arrive at the server, `server` frames at the page).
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


def _control(name: str, seq: int, time: float, command: frames.Command, argument: int = 0) -> dict:
    return {
        "name": name,
        "type": "CONTROL",
        "fields": {"seq": seq, "time": time, "command": int(command), "argument": argument},
        "hex": frames.encode_control(seq, time, command, argument).hex(),
    }


def _state(name: str, seq: int, time: float, state: frames.StateFrame) -> dict:
    def num(x: float):
        return None if np.isnan(x) else x

    return {
        "name": name,
        "type": "STATE",
        "fields": {
            "seq": seq,
            "time": time,
            "ack": state.ack,
            "alignment_error": num(state.alignment_error),
            "tau": state.tau,
            "latency_ms": num(state.latency_ms),
            "flags": int(state.flags),
            "mode": int(state.mode),
            "phase": int(state.phase),
            "errors": state.errors,
            "recorded": state.recorded,
            "haptics": [float(h) for h in state.haptics],
        },
        "hex": frames.encode_state(seq, time, state).hex(),
    }


def build_vectors() -> list[dict]:
    """Each vector: name, type, the fields a codec encodes from, and the expected bytes in hex."""
    vectors: list[dict] = []

    hello = {"protocol": 1, "session_id": "s-1", "scene_id": "tabletop", "bodies": ["world", "hand"], "rate_hz": 60}
    vectors.append(
        {
            "name": "hello",
            "type": "HELLO",
            "fields": {"seq": 0, "time": 0.0, "info": hello},
            "hex": frames.encode_hello(0, 0.0, hello).hex(),
        }
    )

    poses = [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.25, -0.5, 1.125, 0.5, 0.5, 0.5, 0.5]]
    vectors.append(
        {
            "name": "poses",
            "type": "POSES",
            "fields": {"seq": 7, "time": 1.5, "poses": poses},
            "hex": frames.encode_poses(7, 1.5, np.array(poses)).hex(),
        }
    )
    vectors.append(
        {
            "name": "poses_no_bodies",
            "type": "POSES",
            "fields": {"seq": 0, "time": 0.0, "poses": []},
            "hex": frames.encode_poses(0, 0.0, np.zeros((0, 7))).hex(),
        }
    )

    vectors.append(
        {
            "name": "pong",
            "type": "PONG",
            "fields": {"seq": 3, "time": 2.0, "echoed": 12.25, "server_wall_time": 1700000000.5},
            "hex": frames.encode_pong(3, 2.0, 12.25, 1700000000.5).hex(),
        }
    )

    vectors.append(
        {
            "name": "error",
            "type": "ERROR",
            "fields": {"seq": 4, "time": 0.5, "code": 400, "message": "HAND_FRAME must be 1452 bytes"},
            "hex": frames.encode_error(4, 0.5, 400, "HAND_FRAME must be 1452 bytes").hex(),
        }
    )
    vectors.append(
        {
            "name": "error_empty_message",
            "type": "ERROR",
            "fields": {"seq": 5, "time": 0.5, "code": 415, "message": ""},
            "hex": frames.encode_error(5, 0.5, 415, "").hex(),
        }
    )
    utf8 = "état: 2 × frame ✓"
    vectors.append(
        {
            "name": "error_utf8_message",
            "type": "ERROR",
            "fields": {"seq": 6, "time": 0.75, "code": 426, "message": utf8},
            "hex": frames.encode_error(6, 0.75, 426, utf8).hex(),
        }
    )

    # STATE: the common case (teleop, recording, 5 fingertips), before any hand frame, takeover, episode over
    vectors.append(
        _state(
            "state",
            120,
            2.4,
            frames.StateFrame(
                ack=41,
                alignment_error=0.0234,
                tau=0.15,
                latency_ms=3.5,
                flags=frames.StateFlag.ALIGNED
                | frames.StateFlag.RECORDING
                | frames.StateFlag.TRACKING
                | frames.StateFlag.OPERATOR,
                mode=frames.Mode.TELEOP,
                phase=frames.Phase.ACTIVE,
                errors=0,
                recorded=97,
                haptics=np.array([0.0, 0.25, 0.5, 0.75, 1.0], np.float32),
            ),
        )
    )
    vectors.append(
        _state(
            "state_before_first_hand",
            0,
            0.02,
            frames.StateFrame(
                ack=frames.NO_ACK,
                alignment_error=float("nan"),
                tau=0.15,
                latency_ms=float("nan"),
                flags=frames.StateFlag(0),
                mode=frames.Mode.TELEOP,
                phase=frames.Phase.IDLE,
                errors=0,
                recorded=0,
                haptics=np.zeros(0, np.float32),
            ),
        )
    )
    vectors.append(
        _state(
            "state_takeover_aligning",
            3,
            1.25,
            frames.StateFrame(
                ack=7,
                alignment_error=0.2125,
                tau=0.15,
                latency_ms=1.25,
                flags=frames.StateFlag.TRACKING | frames.StateFlag.OPERATOR,
                mode=frames.Mode.TAKEOVER,
                phase=frames.Phase.ALIGNING,
                errors=2,
                recorded=0,
                haptics=np.zeros(5, np.float32),
            ),
        )
    )
    vectors.append(
        _state(
            "state_intervention_done",
            0xFFFFFFFF,
            8.0,
            frames.StateFrame(
                ack=0xFFFFFFFE,
                alignment_error=float("nan"),
                tau=0.1,
                latency_ms=12.75,
                flags=frames.StateFlag.HOLDING | frames.StateFlag.DONE | frames.StateFlag.SUCCESS,
                mode=frames.Mode.INTERVENTION,
                phase=frames.Phase.DONE,
                errors=65536,
                recorded=400,
                haptics=np.array([1.0, 0.125], np.float32),
            ),
        )
    )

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


def _patched(hex_bytes: str, offset: int, new: bytes) -> str:
    data = bytearray(bytes.fromhex(hex_bytes))
    data[offset : offset + len(new)] = new
    return data.hex()


def build_invalid(vectors: list[dict]) -> list[dict]:
    """Malformed frames and the code each decoder answers with (400 malformed, 415 type, 426 version)."""
    by_name = {v["name"]: v["hex"] for v in vectors}
    f32 = lambda x: np.float32(x).tobytes()  # noqa: E731
    f64 = lambda x: np.float64(x).tobytes()  # noqa: E731
    state, control, hand, poses = by_name["state"], by_name["control_record"], by_name["hand_frame"], by_name["poses"]
    out = [
        ("empty", "client", "", 400),
        ("shorter_than_header", "client", by_name["ping"][:30], 400),
        ("bad_magic", "client", _patched(by_name["ping"], 0, b"XD"), 400),
        ("version_2", "server", _patched(poses, 2, b"\x02"), 426),
        ("unknown_type_0x33", "client", _patched(by_name["ping"], 3, b"\x33"), 415),
        ("server_frame_sent_by_client", "client", state, 415),
        ("client_frame_sent_by_server", "server", control, 415),
        ("header_time_nan", "client", _patched(by_name["ping"], 8, f64(np.nan)), 400),
        ("header_time_infinite", "server", _patched(state, 8, f64(np.inf)), 400),
        ("ping_too_long", "client", by_name["ping"] + "00", 400),
        ("hand_frame_too_short", "client", hand[:-2], 400),
        ("hand_frame_nan_joint", "client", _patched(hand, 60, f32(np.nan)), 400),
        ("hand_frame_unknown_input_kind", "client", _patched(hand, 17, b"\x03"), 400),
        ("control_too_short", "client", control[:-2], 400),
        ("control_too_long", "client", control + "00000000", 400),
        ("control_unknown_command_0", "client", _patched(control, 16, b"\x00"), 400),
        ("control_unknown_command_8", "client", _patched(control, 16, b"\x08"), 400),
        ("poses_count_mismatch", "server", poses[:-8], 400),
        ("poses_infinite", "server", _patched(poses, 20, f32(np.inf)), 400),
        ("pong_too_short", "server", by_name["pong"][:-2], 400),
        ("error_length_mismatch", "server", by_name["error"][:-2], 400),
        ("error_invalid_utf8", "server", _patched(by_name["error"], 20, b"\xff"), 400),
        ("hello_not_json", "server", by_name["hello"][:-2], 400),
        ("state_shorter_than_prefix", "server", state[: 2 * 40], 400),
        ("state_haptics_count_mismatch", "server", _patched(state, 35, b"\x06"), 400),
        ("state_trailing_bytes", "server", state + "00000000", 400),
        ("state_unknown_mode_3", "server", _patched(state, 33, b"\x03"), 400),
        ("state_unknown_phase_4", "server", _patched(state, 34, b"\x04"), 400),
        ("state_reserved_flag_bit", "server", _patched(state, 32, b"\x80"), 400),
        ("state_tau_nan", "server", _patched(state, 24, f32(np.nan)), 400),
        ("state_alignment_error_infinite", "server", _patched(state, 20, f32(np.inf)), 400),
        ("state_latency_infinite", "server", _patched(state, 28, f32(-np.inf)), 400),
        ("state_haptic_nan", "server", _patched(state, 44, f32(np.nan)), 400),
    ]
    return [
        {"name": name, "decoder": decoder, "hex": hex_bytes, "code": code} for name, decoder, hex_bytes, code in out
    ]


def enums() -> dict:
    def table(enum_cls) -> dict:
        return {member.name: int(member.value) for member in enum_cls}

    return {
        "FrameType": table(frames.FrameType),
        "ErrorCode": table(frames.ErrorCode),
        "InputKind": table(frames.InputKind),
        "Buttons": table(frames.Button),
        "StateFlag": table(frames.StateFlag),
        "Mode": table(frames.Mode),
        "Phase": table(frames.Phase),
        "Command": table(frames.Command),
    }


def build_file() -> dict:
    vectors = build_vectors()
    return {"protocol": frames.VERSION, "enums": enums(), "vectors": vectors, "invalid": build_invalid(vectors)}


def main() -> None:
    content = build_file()
    VECTORS_PATH.write_text(json.dumps(content, indent=1, allow_nan=False, ensure_ascii=False) + "\n")
    print(
        f"wrote {len(content['vectors'])} vectors and {len(content['invalid'])} invalid frames to {VECTORS_PATH}",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
