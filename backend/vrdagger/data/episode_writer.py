"""EpisodeWriter: appends the steps of one episode being recorded to the store, chunk by chunk.

Crash safety: steps are buffered in memory K at a time (K = `chunk_steps`, ~1 s at 30 Hz). A full buffer is
written, by a background thread so the control loop never waits for the disk (or, `chunk_process=True`, by a
child process: `vrdagger.data.chunk_process`), as one chunk of every array; then progress.json is replaced
atomically (write temp, rename) with the new committed count. At most one chunk is in flight, so a crash loses
at most the steps buffered and the chunk being written. Finalisation resizes the arrays to the exact length,
writes meta.json, fsyncs every file and directory, and renames the directory out of .recording in one step; the
caller then commits the database row.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import time
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np
import zarr

from vrdagger.data.durable_files import fsync_tree, write_json_atomic
from vrdagger.data.episode_finalisation import clamp_segments, finish_directory
from vrdagger.data.paths import check_episode_id
from vrdagger.data.step_record import MODES
from vrdagger.data.store_errors import StoreError
from vrdagger.data.zarr_arrays import IMAGE_CODEC, fill_value_for, truncate, write_chunk_arrays

if TYPE_CHECKING:
    from vrdagger.data.store import EpisodeStore

FORMAT_VERSION = 1
STAGING_PREFIX = ".new-"  # a recording directory before it is visible (see EpisodeWriter)
MAX_STEPS = 1 << 24  # capacity of an array while recording (155 h at 30 Hz); only written chunks use disk


class WriterOptions(TypedDict, total=False):
    """How an `EpisodeWriter` writes (the defaults are its own): steps per chunk, fsync every chunk, chunks
    written in the background, by a child process rather than a thread."""

    chunk_steps: int
    fsync_chunks: bool
    background: bool
    chunk_process: bool


class EpisodeWriter:
    """Appends steps to one episode being recorded. Not thread-safe: one recorder per episode."""

    def __init__(
        self,
        store: EpisodeStore,
        episode_id: str,
        meta: dict,
        chunk_steps: int = 32,
        fsync_chunks: bool = False,
        background: bool = True,
        chunk_process: bool = False,
    ):
        if chunk_steps < 1:
            raise ValueError("chunk_steps must be >= 1")
        self.store = store
        self.episode_id = check_episode_id(episode_id)
        self.chunk_steps = chunk_steps
        self.fsync_chunks = fsync_chunks
        self.directory = store.recording_dir(episode_id)
        if self.directory.exists() or store.exists(episode_id):
            raise StoreError(f"episode {episode_id} already exists")
        # The recording appears under its real name with its lock already held: recovery in another process
        # must never find it unlocked (it would take it for abandoned and salvage it under our feet).
        staging = self.directory.with_name(f"{STAGING_PREFIX}{episode_id}")
        staging.mkdir(parents=True)
        self._lock = open(staging / "lock", "a+")
        fcntl.flock(self._lock, fcntl.LOCK_SH | fcntl.LOCK_NB)  # shared with a chunk writer process, see abandoned()
        os.rename(staging, self.directory)
        self.meta = {
            "format_version": FORMAT_VERSION,
            "id": episode_id,
            "status": "recording",
            "chunk_steps": chunk_steps,
            "modes": list(MODES),
            **meta,
        }
        write_json_atomic(self.directory / "meta.json", self.meta, fsync=fsync_chunks)
        self.group = zarr.open_group(self.directory, mode="a", zarr_format=3)
        self.schema: dict[str, dict] | None = None
        self.arrays: dict[str, zarr.Array] = {}
        self.buffers: dict[str, np.ndarray] = {}
        self.n_buffered = 0
        self.n_flushed = 0  # handed to the chunk writer
        self.n_committed = 0  # on disk and counted by progress.json
        self.segments: list[dict] = []
        self.closed = False
        # chunks are written by one background thread, so the control loop never waits for the disk; at most
        # one chunk is in flight (a second full buffer waits for it), so a crash loses at most the buffered
        # steps and the chunk being written
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="chunk-writer") if background else None
        self.chunk_process = background and chunk_process
        self._in_flight: Future | None = None
        self._in_flight_buffers: dict[str, np.ndarray] | None = None
        self._spare: dict[str, np.ndarray] | None = None

    @property
    def n_steps(self) -> int:
        return self.n_flushed + self.n_buffered

    # --- schema --------------------------------------------------------------------------------------------
    def _schema_from(self, row: dict[str, np.ndarray]) -> dict[str, dict]:
        schema = {}
        for name, value in row.items():
            schema[name] = {"dtype": str(value.dtype), "shape": list(value.shape)}
        return schema

    def _create_arrays(self, schema: dict[str, dict]) -> None:
        self.schema = schema
        for name, spec in schema.items():
            shape = tuple(spec["shape"])
            parent, _, leaf = name.rpartition("/")
            group = self.group.require_group(parent) if parent else self.group
            is_image = name.startswith("camera/")
            kwargs: dict[str, Any] = {"compressors": [IMAGE_CODEC]} if is_image else {}
            self.arrays[name] = group.create_array(
                leaf,
                shape=(MAX_STEPS, *shape),
                chunks=(self.chunk_steps, *shape),
                dtype=spec["dtype"],
                fill_value=fill_value_for(spec["dtype"]),
                **kwargs,
            )
            self.buffers[name] = np.empty((self.chunk_steps, *shape), dtype=spec["dtype"])
        self._write_progress(self.n_committed)

    def _progress(self, committed: int, segments: list[dict] | None = None) -> dict:
        """The commit marker's content: progress.json says `committed` steps are on disk."""
        return {
            "committed_steps": committed,
            "schema": self.schema,
            "segments": self.segments if segments is None else segments,
            "time": time.time(),
        }

    def _write_progress(self, committed: int, segments: list[dict] | None = None) -> None:
        write_json_atomic(
            self.directory / "progress.json", self._progress(committed, segments), fsync=self.fsync_chunks
        )

    # --- appending -----------------------------------------------------------------------------------------
    def append_row(self, row: dict[str, np.ndarray]) -> int:
        """Append one step given as field name -> value (numpy). Returns the step index."""
        if self.closed:
            raise StoreError("episode is closed")
        schema = self.schema
        if schema is None:
            schema = self._schema_from(row)
            self._create_arrays(schema)
        if row.keys() != schema.keys():
            missing, extra = schema.keys() - row.keys(), row.keys() - schema.keys()
            raise StoreError(
                f"step fields differ from the episode's first step: missing {sorted(missing)}, "
                f"unexpected {sorted(extra)}"
            )
        slot = self.n_buffered
        for name, value in row.items():
            buffer = self.buffers[name]
            if value.shape != buffer.shape[1:]:
                raise StoreError(f"{name} has shape {value.shape}, the episode's is {buffer.shape[1:]}")
            buffer[slot] = value
        self.n_buffered += 1
        if self.n_buffered == self.chunk_steps:
            self.flush()
        return self.n_steps - 1

    def flush(self, wait: bool = False) -> None:
        """Hand the buffered steps to the chunk writer (which writes them, then moves the commit marker)."""
        if self.n_buffered and self.schema is not None:
            start, stop = self.n_flushed, self.n_flushed + self.n_buffered
            buffers, segments = self.buffers, [dict(segment) for segment in self.segments]
            if self._pool is None:
                self._write_chunk(buffers, start, stop, segments)
            else:
                self.wait()
                self.buffers = self._spare or {name: np.empty_like(b) for name, b in buffers.items()}
                self._spare = None
                self._in_flight_buffers = buffers
                self._in_flight = self._pool.submit(self._write_chunk, buffers, start, stop, segments)
            self.n_flushed, self.n_buffered = stop, 0
        if wait:
            self.wait()

    def wait(self) -> None:
        """Wait for the chunk in flight; a write error surfaces here."""
        if self._in_flight is not None:
            in_flight, self._in_flight = self._in_flight, None
            in_flight.result()
            self._spare, self._in_flight_buffers = self._in_flight_buffers, None  # written (and sent): reusable

    def _write_chunk(self, buffers: dict[str, np.ndarray], start: int, stop: int, segments: list[dict]) -> None:
        if self.chunk_process:  # the child writes the chunk and the marker; this thread only waits for it
            from vrdagger.data import chunk_process

            chunk_process.shared().write(
                self.directory, buffers, start, stop, self._progress(stop, segments), self.fsync_chunks
            )
            self.n_committed = stop
            return
        write_chunk_arrays(self.arrays, buffers, start, stop)
        if self.fsync_chunks:
            fsync_tree(self.directory)
        self._write_progress(stop, segments)
        self.n_committed = stop  # only once the marker says so: what is counted committed, recovery finds

    def set_segments(self, segments: list[dict]) -> None:
        """Segments as the recorder knows them; saved with the next commit marker and in the final meta."""
        self.segments = [dict(segment) for segment in segments]

    # --- closing -------------------------------------------------------------------------------------------
    def close(self, final_meta: dict) -> dict:
        """Finalise: last partial chunk, exact shapes, meta.json, fsync, atomic rename. Returns the meta."""
        if self.closed:
            raise StoreError("episode is closed")
        self.flush(wait=True)
        for name, array in self.arrays.items():
            truncate(self.directory, array, name, self.n_committed, self.chunk_steps)
        final = {
            **self.meta,
            **final_meta,
            "n_steps": self.n_committed,
            "schema": self.schema or {},
            "segments": clamp_segments(final_meta.get("segments", self.segments), self.n_committed),
        }
        final.setdefault("status", "finalised")
        if final["status"] == "recording":
            final["status"] = "finalised"
        finish_directory(self.store, self.episode_id, self.directory, final)
        self._release()
        return final

    def write_arrays(self, arrays: dict[str, np.ndarray]) -> dict:
        """Write whole arrays at once (same length T) and finalise."""
        lengths = {value.shape[0] for value in arrays.values()}
        if len(lengths) != 1:
            raise StoreError(f"arrays have different lengths: {sorted(lengths)}")
        n = lengths.pop()
        schema = {name: {"dtype": str(value.dtype), "shape": list(value.shape[1:])} for name, value in arrays.items()}
        self._create_arrays(schema)
        for name, value in arrays.items():
            self.arrays[name][:n] = value
        self.n_committed = self.n_flushed = n
        return self.close({"segments": self.meta.get("segments", [])})

    def abandon(self) -> None:
        """Leave the recording for recovery (used on errors; a crash does the same implicitly)."""
        self._release()

    def _release(self) -> None:
        self.closed = True
        if self._pool is not None:
            with contextlib.suppress(Exception):
                self.wait()
            self._pool.shutdown(wait=True)
        with contextlib.suppress(Exception):
            self._lock.close()
