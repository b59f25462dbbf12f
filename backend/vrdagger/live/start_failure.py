"""A live session that cannot start: the ERROR frame (code 500) its socket gets instead of HELLO.

Building an actor can fail where the request that created the session could not see it coming: the checkpoint
was replaced by a file that no longer loads, a scene asset went missing, the worker ran out of memory. The operator
must then read why, not stare at a page that waits forever. Embedded, the hub sends the frame itself; on a worker
(Redis), the task answers the socket's greeting with it: the socket side subscribes to the session's channel
before it sends HELLO, so a frame published in answer to HELLO cannot be lost to a subscription not yet made.
"""

from __future__ import annotations

import re
import time

from vrdagger.live.envelope import KIND_HELLO, KIND_STOP
from vrdagger.protocol import frames

_ERROR = bytes([frames.FrameType.ERROR])  # the header's type byte (offset 3)
_DIRECTORIES = re.compile(r"(?:/[^/\s:'\"]+)+/")  # absolute directories: server paths are not the operator's


def failure_frame(exc: BaseException) -> bytes:
    reason = _DIRECTORIES.sub("", str(exc).splitlines()[0] if str(exc) else "")
    message = f"the live session could not start: {type(exc).__name__}{': ' + reason if reason else ''}"
    return frames.encode_error(0, 0.0, frames.ErrorCode.SERVER_FAILURE, message)


def is_failure(frame: bytes) -> bool:
    """An ERROR frame with code 500 (the socket closes after it)."""
    if frame[3:4] != _ERROR:
        return False
    _, body = frames.decode_server_frame(frame)
    return isinstance(body, frames.ErrorBody) and body.code == frames.ErrorCode.SERVER_FAILURE


def answer_greeting(endpoint, frame: bytes, timeout_s: float = 10.0) -> bool:
    """Publish `frame` in answer to the first HELLO on `endpoint`; False when none came in time or STOP came first."""
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        for message in endpoint.receive(left):
            if message[:1] == KIND_STOP:
                return False
            if message[:1] == KIND_HELLO:
                endpoint.publish([(frame, False)])
                return True
    return False
