"""The ERROR 500 of a session that cannot start: its message, and the answer to the socket's greeting."""

from __future__ import annotations

from vrdagger.live.envelope import KIND_BINARY, KIND_HELLO, envelope, stop_message
from vrdagger.live.in_process_bus import InProcessBus
from vrdagger.live.start_failure import answer_greeting, failure_frame, is_failure
from vrdagger.protocol import frames


def test_the_failure_frame_names_the_error_without_server_directories():
    frame = failure_frame(OSError("/srv/vrdagger/data/runs/valve/policy.pt: truncated\nTraceback line"))
    header, error = frames.decode_server_frame(frame)
    assert isinstance(error, frames.ErrorBody)
    code, message = error
    assert header.type == frames.FrameType.ERROR and code == frames.ErrorCode.SERVER_FAILURE
    assert message == "the live session could not start: OSError: policy.pt: truncated"
    assert is_failure(frame)
    assert not is_failure(frames.encode_error(1, 0.0, frames.ErrorCode.MALFORMED, "bad frame"))
    error = frames.decode_server_frame(failure_frame(RuntimeError()))[1]
    assert isinstance(error, frames.ErrorBody) and error.message == "the live session could not start: RuntimeError"


def _bus_with(*messages: bytes) -> tuple[InProcessBus, list[bytes]]:
    bus, published = InProcessBus(), []
    bus.subscribe(lambda frame, droppable: published.append(frame))
    for message in messages:
        bus.send(message)
    return bus, published


def test_the_greeting_is_answered_once_with_the_failure():
    frame = failure_frame(ValueError("no scene"))
    bus, published = _bus_with(envelope(KIND_BINARY, b"hand frame"), envelope(KIND_HELLO), envelope(KIND_HELLO))
    assert answer_greeting(bus, frame, timeout_s=1.0)
    assert published == [frame]


def test_no_answer_after_a_stop_or_without_a_greeting():
    bus, published = _bus_with(stop_message(), envelope(KIND_HELLO))
    assert not answer_greeting(bus, failure_frame(ValueError("x")), timeout_s=1.0)
    bus, published_too = _bus_with()
    assert not answer_greeting(bus, failure_frame(ValueError("x")), timeout_s=0.05)
    assert published == published_too == []
