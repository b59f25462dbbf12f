"""Chunk writes in a child process, for recorders that share their interpreter with a control loop.

zarr's write path is Python (its codec pipeline runs on an asyncio loop in zarr's I/O thread): one chunk of a live
session's arrays holds the GIL for a good part of a 50 Hz control period, and a control step that needs the GIL
meanwhile waits (docs/dataset.md has the measured stall). In a child process the writes take nothing from the
control loop's interpreter. The caller sends a chunk's buffers (one pickle) and blocks until the child answers,
so the store's commit protocol is unchanged: at most one chunk in flight per episode, progress.json replaced only
after its chunk is on disk. One child serves every episode of its parent.

The child is `python -m vrdagger.data.chunk_process` on a pipe, not a multiprocessing pool: a Celery prefork
worker's children are daemonic, and multiprocessing refuses to start processes from those. The child ends when
its stdin closes, so it never outlives its parent by more than the chunk it is writing.
"""

from __future__ import annotations

import fcntl
import pickle
import struct
import subprocess
import sys
import threading
from collections import OrderedDict
from collections.abc import Iterable
from pathlib import Path
from typing import IO, Any

import numpy as np
import zarr

from vrdagger.data.durable_files import fsync_tree, write_json_atomic
from vrdagger.data.store_errors import StoreError
from vrdagger.data.zarr_arrays import member_array, write_chunk_arrays

LENGTH = struct.Struct("<Q")
OPEN_EPISODES = 8  # arrays the child keeps open, most recently written episodes first


def _send(stream: IO[bytes], payload: Any) -> None:
    data = pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(LENGTH.pack(len(data)) + data)
    stream.flush()


def _receive(stream: IO[bytes]) -> Any:
    header = stream.read(LENGTH.size)
    if len(header) < LENGTH.size:
        raise EOFError
    (length,) = LENGTH.unpack(header)
    return pickle.loads(stream.read(length))


class ChunkWriterProcess:
    """The parent's handle on the child; `write` may be called from any thread (one request at a time)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._child: subprocess.Popen | None = None

    def _started(self) -> subprocess.Popen:
        if self._child is None or self._child.poll() is not None:
            self._child = subprocess.Popen(
                [sys.executable, "-m", "vrdagger.data.chunk_process"], stdin=subprocess.PIPE, stdout=subprocess.PIPE
            )
        return self._child

    def write(
        self, directory: Path, buffers: dict[str, np.ndarray], start: int, stop: int, progress: dict, fsync: bool
    ) -> None:
        with self._lock:
            child = self._started()
            assert child.stdin is not None and child.stdout is not None  # Popen(stdin=PIPE, stdout=PIPE) sets both
            try:
                _send(child.stdin, (str(directory), buffers, start, stop, progress, fsync))
                error = _receive(child.stdout)
            except (OSError, EOFError) as exc:
                child.kill()
                raise StoreError(f"the chunk writer process died (exit code {child.wait()}): {exc!r}") from None
        if error is not None:
            raise StoreError(f"chunk [{start}, {stop}) of {directory.name}: {error}")

    def close(self) -> None:
        with self._lock:
            if self._child is not None and self._child.poll() is None and self._child.stdin is not None:
                self._child.stdin.close()
                self._child.wait(30)


_shared: ChunkWriterProcess | None = None
_shared_lock = threading.Lock()


def shared() -> ChunkWriterProcess:
    global _shared
    with _shared_lock:
        if _shared is None:
            _shared = ChunkWriterProcess()
        return _shared


# ---- the child ---------------------------------------------------------------------------------------------
_open: OrderedDict[str, dict[str, zarr.Array]] = OrderedDict()


def _arrays(directory: str, names: Iterable[str]) -> dict[str, zarr.Array]:
    arrays = _open.get(directory)
    if arrays is None:
        group = zarr.open_group(directory, mode="r+", zarr_format=3)
        arrays = {name: member_array(group, name) for name in names}
        _open[directory] = arrays
        while len(_open) > OPEN_EPISODES:
            _open.popitem(last=False)
    _open.move_to_end(directory)
    return arrays


def write_chunk(
    directory: str, buffers: dict[str, np.ndarray], start: int, stop: int, progress: dict, fsync: bool
) -> None:
    """The chunk [start, stop) of every array, then the commit marker, holding the recording's lock (shared)
    so that recovery cannot salvage the episode under this write if the recording process has died meanwhile."""
    with open(Path(directory) / "lock", "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            raise StoreError("recovery holds the recording (its recording process died): chunk not written") from None
        write_chunk_arrays(_arrays(directory, buffers), buffers, start, stop)
        if fsync:
            fsync_tree(Path(directory))
        write_json_atomic(Path(directory) / "progress.json", progress, fsync=fsync)


def serve(requests: IO[bytes], replies: IO[bytes]) -> None:
    while True:
        try:
            request = _receive(requests)
        except EOFError:
            return
        try:
            write_chunk(*request)
            _send(replies, None)
        except Exception as exc:  # noqa: BLE001 - the parent raises it for the episode it concerns
            _send(replies, f"{type(exc).__name__}: {exc}")


if __name__ == "__main__":
    serve(sys.stdin.buffer, sys.stdout.buffer)
