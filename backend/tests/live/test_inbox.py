"""The actor's inbox: bounded (the newest kept, the dropped counted), drained at once, with a timed wait."""

from __future__ import annotations

import threading
import time

from vrdagger.live.inbox import Inbox


def test_the_newest_messages_are_kept_and_the_dropped_counted():
    inbox = Inbox(maxlen=3)
    inbox.put([bytes([i]) for i in range(5)])
    assert inbox.take_all(0) == [b"\x02", b"\x03", b"\x04"] and inbox.dropped == 2
    assert inbox.take_all(0) == []


def test_a_wait_ends_when_a_message_arrives():
    inbox = Inbox()
    threading.Timer(0.05, inbox.put, args=([b"x"],)).start()
    start = time.monotonic()
    assert inbox.take_all(5.0) == [b"x"]
    assert time.monotonic() - start < 2.0
