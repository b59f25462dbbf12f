"""Stream a directory (or one file) as a tar archive, without building the archive on disk.

A thread writes the tar into a bounded queue; the generator hands the blocks out as they come, so memory stays
at a few MiB whatever the export's size.
"""

from __future__ import annotations

import io
import queue
import tarfile
import threading
from collections.abc import Iterator
from pathlib import Path

BLOCK = 1 << 20
_DONE = object()


class _QueueWriter(io.RawIOBase):
    def __init__(self, blocks: queue.Queue):
        self.blocks = blocks
        self.buffer = bytearray()
        self.cancelled = False

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        if self.cancelled:
            raise BrokenPipeError("the client went away")
        self.buffer += data
        if len(self.buffer) >= BLOCK:
            self.blocks.put(bytes(self.buffer))
            self.buffer.clear()
        return len(data)

    def flush_all(self) -> None:
        if self.buffer:
            self.blocks.put(bytes(self.buffer))
            self.buffer.clear()


def _write_tar(source: Path, arcname: str, writer: _QueueWriter) -> None:
    with tarfile.open(fileobj=writer, mode="w|", format=tarfile.PAX_FORMAT) as tar:
        tar.add(source, arcname=arcname, recursive=False)
        if source.is_dir():
            for path in sorted(source.rglob("*")):
                tar.add(path, arcname=f"{arcname}/{path.relative_to(source).as_posix()}", recursive=False)
    writer.flush_all()


def iter_tar(source: Path, arcname: str) -> Iterator[bytes]:
    blocks: queue.Queue = queue.Queue(maxsize=8)
    writer = _QueueWriter(blocks)
    failure: list[BaseException] = []

    def run() -> None:
        try:
            _write_tar(source, arcname, writer)
        except BaseException as error:  # noqa: BLE001 - handed to the consumer
            failure.append(error)
        finally:
            blocks.put(_DONE)

    thread = threading.Thread(target=run, name="tar-stream", daemon=True)
    thread.start()
    try:
        while (block := blocks.get()) is not _DONE:
            yield block
    finally:
        writer.cancelled = True
        while thread.is_alive():  # unblock a writer waiting on a full queue
            try:
                blocks.get(timeout=0.1)
            except queue.Empty:
                pass
        thread.join()
    if failure and not isinstance(failure[0], BrokenPipeError):
        raise failure[0]
