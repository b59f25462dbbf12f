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

from vrdagger.protocol import frames
from vrdagger.protocol.client_frame_vectors import client_frame_vectors
from vrdagger.protocol.invalid_frame_vectors import invalid_frame_vectors
from vrdagger.protocol.server_frame_vectors import server_frame_vectors

VECTORS_PATH = Path(__file__).resolve().parents[3] / "docs" / "protocol-vectors.json"


def build_vectors() -> list[dict]:
    """Each vector: name, type, the fields a codec encodes from, and the expected bytes in hex."""
    return server_frame_vectors() + client_frame_vectors()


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
    return {"protocol": frames.VERSION, "enums": enums(), "vectors": vectors, "invalid": invalid_frame_vectors(vectors)}


def main() -> None:
    content = build_file()
    VECTORS_PATH.write_text(json.dumps(content, indent=1, allow_nan=False, ensure_ascii=False) + "\n")
    print(
        f"wrote {len(content['vectors'])} vectors and {len(content['invalid'])} invalid frames to {VECTORS_PATH}",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
