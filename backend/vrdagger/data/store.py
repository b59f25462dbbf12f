"""The episode store: per-step arrays under DATA_DIR, chunked, append-only, crash-safe. No database here.

Layout (docs/dataset.md has the full description)::

    DATA_DIR/episodes/.recording/<id>/     an episode being recorded (a zarr v3 group)
        lock                               flock, shared: held by the recording process (gone when it dies)
                                           and by its chunk writer while it writes; recovery takes it exclusively
        meta.json                          episode metadata, status "recording"
        progress.json                      {"committed_steps": n, "schema": {...}}: the commit marker
        t/ wall_time/ sim_time/ proprio/ ... camera/<name>/ stream_time/<name>/   zarr arrays, chunk = K steps
    DATA_DIR/episodes/<id[:2]>/<id>/       finalised or interrupted episodes (same group, exact shapes)
    DATA_DIR/episodes/.quarantine/<id>/    directories recovery found without a database row

Why zarr and not HDF5: every zarr chunk is its own file, written once and never touched again, so a process
killed mid-write can only damage a chunk that the commit marker does not yet count; HDF5 keeps one file whose
internal B-trees and free-space metadata are updated in place, and a kill at the wrong moment can make the whole
file unreadable (SWMR narrows but does not close this, and cannot add datasets while writing).

Crash safety: steps are buffered in memory K at a time (K = `chunk_steps`, ~1 s at 30 Hz). A full buffer is
written, by a background thread so the control loop never waits for the disk (or, `chunk_process=True`, by a
child process: `vrdagger.data.chunk_process`), as one chunk of every array; then progress.json is replaced
atomically (write temp, rename) with the new committed count. At most one chunk is in flight, so a crash loses
at most the steps buffered and the chunk being written. Finalisation resizes the arrays to the exact length,
writes meta.json, fsyncs every file and directory, and renames the directory out of .recording in one step; the
caller then commits the database row. `salvage()` turns an abandoned recording
into a readable interrupted episode of exactly its committed steps.
"""

from __future__ import annotations

import asyncio
import contextlib
import fcntl
import json
import os
import shutil
import time
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import zarr
from zarr.codecs import BloscCodec
from zarr.core.sync import sync

from vrdagger.data.paths import check_episode_id, check_name, inside

FORMAT_VERSION = 1
STAGING_PREFIX = ".new-"  # a recording directory before it is visible (see EpisodeWriter)
MAX_STEPS = 1 << 24  # capacity of an array while recording (155 h at 30 Hz); only written chunks use disk
MODES = ("policy", "human", "idle", "paused")
N_KEYPOINTS = 25  # WebXR hand joints: wrist, thumb-metacarpal ... pinky-finger-tip
KEYPOINT_WIDTH = 7  # position xyz + quaternion (w, x, y, z), as in the protocol's HAND_FRAME

IMAGE_CODEC = BloscCodec(cname="lz4", clevel=1, shuffle="noshuffle")  # images: fast; numbers: zarr's zstd


class StoreError(RuntimeError):
    pass


class EpisodeNotFound(StoreError):
    pass


@dataclass(slots=True)
class StepRecord:
    """One control step, every stream aligned to it on the recorder's clock.

    t: seconds on the shared clock since the recording started (the recorder fills it when None); wall_time:
    Unix time; sim_time: MuJoCo time. sim_state: the flat mjSTATE_INTEGRATION vector (float64) whose spec id
    the episode metadata names. keypoints: raw human hand keypoints (25, 7) or None (policy steps).
    cameras: name -> (H, W, 3) uint8. stream_times: the clock time each held value was sampled at
    ("keypoints", "camera/<name>"), so alignment can be checked after the fact.
    """

    sim_time: float
    proprio: np.ndarray
    joint_targets: np.ndarray
    ee_delta: np.ndarray
    sim_state: np.ndarray
    keypoints: np.ndarray | None = None
    mode: str = "policy"
    alignment_error: float = float("nan")
    aligned: bool = True
    recording: bool = True
    cameras: dict[str, np.ndarray] = field(default_factory=dict)
    t: float | None = None
    wall_time: float | None = None
    stream_times: dict[str, float] = field(default_factory=dict)


# field name -> dtype; shapes come from the first step
SCALAR_FIELDS = {
    "t": "float64",
    "wall_time": "float64",
    "sim_time": "float64",
    "mode": "uint8",
    "alignment_error": "float32",
    "aligned": "bool",
    "recording": "bool",
    "segment": "int16",
    "keypoints_valid": "bool",
}
VECTOR_FIELDS = {
    "proprio": "float32",
    "joint_targets": "float32",
    "ee_delta": "float32",
    "sim_state": "float64",
    "keypoints": "float32",
}


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        _fsync_file(path)


def fsync_tree(root: Path) -> None:
    """fsync every file and directory under root; in parallel, since the journal commits them together."""
    files, directories = [], []
    for directory, _dirs, names in os.walk(root):
        files.extend(Path(directory) / name for name in names)
        directories.append(Path(directory))
    with ThreadPoolExecutor(max_workers=16) as pool:
        list(pool.map(_fsync_file, files))
        list(pool.map(_fsync_dir, directories))


def write_json_atomic(path: Path, payload: dict, fsync: bool = True) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w") as handle:
        json.dump(payload, handle, indent=1, default=_json_default)
        handle.flush()
        if fsync:
            os.fsync(handle.fileno())
    os.replace(tmp, path)
    if fsync:
        _fsync_dir(path.parent)


def write_chunk_arrays(arrays: dict[str, zarr.Array], buffers: dict[str, np.ndarray], start: int, stop: int) -> None:
    """Rows [start, stop) of every array from the first stop - start rows of its buffer."""
    count = stop - start

    async def write_all() -> None:  # one trip through zarr's event loop for all arrays, written concurrently
        await asyncio.gather(
            *(array._async_array.setitem(slice(start, stop), buffers[name][:count]) for name, array in arrays.items())
        )

    sync(write_all())


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if hasattr(value, "isoformat"):
        return value.isoformat()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def read_json(path: Path) -> dict:
    with open(path) as handle:
        return json.load(handle)


class EpisodeStore:
    """Where episodes live on disk. Every id that comes in is checked before it becomes a path."""

    def __init__(self, data_dir: Path | str):
        self.data_dir = Path(data_dir)
        self.root = self.data_dir / "episodes"
        self.recording_root = self.root / ".recording"
        self.quarantine_root = self.root / ".quarantine"
        self.media_root = self.data_dir / "media"

    # --- paths -------------------------------------------------------------------------------------------
    def relative_path(self, episode_id: str) -> str:
        check_episode_id(episode_id)
        return f"episodes/{episode_id[:2]}/{episode_id}"

    def final_dir(self, episode_id: str) -> Path:
        return self.data_dir / self.relative_path(episode_id)

    def recording_dir(self, episode_id: str) -> Path:
        return self.recording_root / check_episode_id(episode_id)

    def resolve(self, store_path: str) -> Path:
        """A store_path from the database, resolved and kept inside DATA_DIR."""
        return inside(self.data_dir, store_path)

    def exists(self, episode_id: str) -> bool:
        return (self.final_dir(episode_id) / "meta.json").exists()

    def final_ids(self) -> list[str]:
        if not self.root.exists():
            return []
        found = []
        for prefix in self.root.iterdir():
            if prefix.name.startswith(".") or not prefix.is_dir():
                continue
            found.extend(p.name for p in prefix.iterdir() if p.is_dir() and not p.name.startswith("."))
        return sorted(found)

    def recording_ids(self) -> list[str]:
        if not self.recording_root.exists():
            return []
        return sorted(p.name for p in self.recording_root.iterdir() if p.is_dir() and not p.name.startswith("."))

    def stale_staging_dirs(self, older_than_s: float = 600.0) -> list[Path]:
        """Staging directories of writers that died before their recording became visible."""
        if not self.recording_root.exists():
            return []
        cutoff = time.time() - older_than_s
        stale = []
        for path in self.recording_root.iterdir():
            if path.name.startswith(STAGING_PREFIX):
                with contextlib.suppress(FileNotFoundError):  # a live writer just renamed it into place
                    if path.stat().st_mtime < cutoff:
                        stale.append(path)
        return stale

    # --- writing -----------------------------------------------------------------------------------------
    def create(
        self,
        episode_id: str,
        meta: dict,
        chunk_steps: int = 32,
        fsync_chunks: bool = False,
        background: bool = True,
        chunk_process: bool = False,
    ) -> EpisodeWriter:
        return EpisodeWriter(
            self,
            episode_id,
            meta,
            chunk_steps=chunk_steps,
            fsync_chunks=fsync_chunks,
            background=background,
            chunk_process=chunk_process,
        )

    def write_episode(self, episode_id: str, meta: dict, arrays: dict[str, np.ndarray]) -> dict:
        """Write a complete episode from whole arrays (derived datasets, imports), with the same atomicity."""
        writer = EpisodeWriter(self, episode_id, meta, background=False)
        try:
            final = writer.write_arrays(arrays)
        except BaseException:
            writer.abandon()
            raise
        return final

    # --- reading -----------------------------------------------------------------------------------------
    def open(self, episode_id: str) -> EpisodeReader:
        directory = self.final_dir(episode_id)
        if not (directory / "meta.json").exists():
            raise EpisodeNotFound(f"episode {episode_id} is not in the store")
        return EpisodeReader(directory)

    # --- recovery ----------------------------------------------------------------------------------------
    @contextlib.contextmanager
    def abandoned(self, episode_id: str) -> Iterator[bool]:
        """Yield True, holding its lock, if the recording of `episode_id` has no live writer.

        Writers hold the lock shared (the recording process, and a chunk writer process for the chunk it is
        writing, which may finish after its parent died); recovery needs it exclusively."""
        directory = self.recording_dir(episode_id)
        lock_path = directory / "lock"
        try:
            handle = open(lock_path, "a+")
        except FileNotFoundError:
            yield directory.exists()
            return
        try:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                yield False  # a live process is recording it
                return
            yield True
        finally:
            handle.close()

    def salvage(self, episode_id: str) -> dict:
        """Make an abandoned recording readable: truncate to its committed steps, mark it interrupted, move it
        to its final place. Returns the final metadata. The caller must hold `abandoned()`."""
        directory = self.recording_dir(episode_id)
        meta_path = directory / "meta.json"
        meta: dict[str, Any] = read_json(meta_path) if meta_path.exists() else {"id": episode_id}
        progress_path = directory / "progress.json"
        progress: dict[str, Any] = read_json(progress_path) if progress_path.exists() else {"committed_steps": 0}
        committed = int(progress.get("committed_steps", 0))
        if progress.get("schema") is None:
            committed = 0
        schema: dict[str, dict] = progress.get("schema") or {}
        duration = 0.0
        if schema:
            group = zarr.open_group(directory, mode="a")
            chunk_steps = int(meta.get("chunk_steps", 32))
            for name in schema:
                _truncate(directory, member_array(group, name), name, committed, chunk_steps)
            if committed and "t" in schema:
                duration = float(np.asarray(member_array(group, "t")[committed - 1]))
        final = {
            **meta,
            "status": "interrupted",
            "n_steps": committed,
            "schema": schema,
            "duration_s": duration,
            "interrupted_at": time.time(),
        }
        final.setdefault("segments", [])
        final["segments"] = _clamp_segments(progress.get("segments", final["segments"]), committed)
        _finish_directory(self, episode_id, directory, final)
        return final

    def quarantine(self, directory: Path) -> Path:
        self.quarantine_root.mkdir(parents=True, exist_ok=True)
        target = self.quarantine_root / f"{directory.name}-{int(time.time() * 1000)}"
        os.replace(directory, target)
        return target

    def delete(self, episode_id: str) -> None:
        for directory in (
            self.final_dir(episode_id),
            self.recording_dir(episode_id),
            self.media_root / check_episode_id(episode_id),
        ):
            shutil.rmtree(directory, ignore_errors=True)


def member_array(group: zarr.Group, name: str) -> zarr.Array:
    """The array `name` of an episode's group; a group found in its place means the store is damaged."""
    member = group[name]
    if not isinstance(member, zarr.Array):
        raise StoreError(f"{group.store_path}: {name!r} is a group, not an array")
    return member


def _truncate(directory: Path, array: zarr.Array, name: str, n_steps: int, chunk_steps: int) -> None:
    """Shrink an array to n_steps without zarr enumerating every chunk of its capacity: only chunks we wrote
    exist, so delete those past the end by listing them."""
    sync(array._async_array.resize((n_steps, *array.shape[1:]), delete_outside_chunks=False))
    chunk_dir = directory / name / "c"
    if not chunk_dir.exists():
        return
    first_dropped = -(-n_steps // chunk_steps)
    for entry in chunk_dir.iterdir():
        if entry.name.isdigit() and int(entry.name) >= first_dropped:
            if entry.is_dir():
                shutil.rmtree(entry)
            else:
                entry.unlink()


def _clamp_segments(segments: list[dict], n_steps: int) -> list[dict]:
    kept = []
    for segment in segments:
        if segment["start_step"] >= n_steps and n_steps > 0:
            continue
        end = segment.get("end_step")
        kept.append({**segment, "end_step": n_steps if end is None else min(end, n_steps)})
    return kept


def _finish_directory(store: EpisodeStore, episode_id: str, directory: Path, final_meta: dict) -> None:
    """The atomic step: meta.json, fsync everything, rename out of .recording.

    The caller holds the recording's lock throughout: the lock file goes with the directory and is removed only
    once the rename is done, so recovery in another process never sees an unlocked half-finished recording."""
    write_json_atomic(directory / "meta.json", final_meta, fsync=False)
    fsync_tree(directory)
    target = store.final_dir(episode_id)
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.exists():
        raise StoreError(f"episode {episode_id} already exists in the store")
    os.replace(directory, target)
    with contextlib.suppress(FileNotFoundError):
        (target / "lock").unlink()
    _fsync_dir(target.parent)
    _fsync_dir(directory.parent)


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
                fill_value=_fill_value(spec["dtype"]),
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
            _truncate(self.directory, array, name, self.n_committed, self.chunk_steps)
        final = {
            **self.meta,
            **final_meta,
            "n_steps": self.n_committed,
            "schema": self.schema or {},
            "segments": _clamp_segments(final_meta.get("segments", self.segments), self.n_committed),
        }
        final.setdefault("status", "finalised")
        if final["status"] == "recording":
            final["status"] = "finalised"
        _finish_directory(self.store, self.episode_id, self.directory, final)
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


def _fill_value(dtype: str):
    kind = np.dtype(dtype).kind
    if kind == "f":
        return float("nan")
    if kind == "b":
        return False
    return 0


class EpisodeReader:
    """Read access to one finalised or interrupted episode."""

    def __init__(self, directory: Path):
        self.directory = directory
        self.meta = read_json(directory / "meta.json")
        self.n_steps = int(self.meta.get("n_steps", 0))
        self.schema: dict[str, dict] = self.meta.get("schema", {})
        self._group = zarr.open_group(directory, mode="r") if self.schema else None

    @property
    def id(self) -> str:
        return self.meta["id"]

    @property
    def status(self) -> str:
        return self.meta["status"]

    @property
    def fields(self) -> list[str]:
        return list(self.schema)

    @property
    def cameras(self) -> list[str]:
        return [name.removeprefix("camera/") for name in self.schema if name.startswith("camera/")]

    def has(self, name: str) -> bool:
        return name in self.schema

    def read(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        if self._group is None or name not in self.schema:  # no group: the episode has no steps, so no fields
            raise KeyError(f"episode {self.id} has no field {name!r} (has {sorted(self.schema)})")
        stop = self.n_steps if stop is None else min(stop, self.n_steps)
        return np.asarray(member_array(self._group, name)[start:stop])

    def camera(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        check_name(name, "camera name")
        return self.read(f"camera/{name}", start, stop)

    def modes(self) -> list[str]:
        codes = self.read("mode")
        names = self.meta.get("modes", list(MODES))
        return [names[code] for code in codes]

    def size_bytes(self) -> int:
        return sum(p.stat().st_size for p in self.directory.rglob("*") if p.is_file())


def step_row(step: StepRecord, segment: int) -> dict[str, np.ndarray]:
    """Turn a StepRecord into the store's field -> value row (fixed dtypes)."""
    if step.mode not in MODES:
        raise StoreError(f"unknown mode {step.mode!r} (one of {', '.join(MODES)})")
    if step.keypoints is None:
        keypoints = np.full((N_KEYPOINTS, KEYPOINT_WIDTH), np.nan, dtype=np.float32)
        valid = False
    else:
        keypoints = np.asarray(step.keypoints, dtype=np.float32)
        if keypoints.shape != (N_KEYPOINTS, KEYPOINT_WIDTH):
            raise StoreError(f"keypoints must be ({N_KEYPOINTS}, {KEYPOINT_WIDTH}), got {keypoints.shape}")
        valid = True
    row = {
        "t": np.float64(step.t),
        "wall_time": np.float64(step.wall_time),
        "sim_time": np.float64(step.sim_time),
        "mode": np.uint8(MODES.index(step.mode)),
        "alignment_error": np.float32(step.alignment_error),
        "aligned": np.bool_(step.aligned),
        "recording": np.bool_(step.recording),
        "segment": np.int16(segment),
        "keypoints_valid": np.bool_(valid),
        "proprio": np.asarray(step.proprio, dtype=np.float32),
        "joint_targets": np.asarray(step.joint_targets, dtype=np.float32),
        "ee_delta": np.asarray(step.ee_delta, dtype=np.float32),
        "sim_state": np.asarray(step.sim_state, dtype=np.float64),
        "keypoints": keypoints,
    }
    for name, image in step.cameras.items():
        check_name(name, "camera name")
        image = np.asarray(image)
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            raise StoreError(f"camera {name!r} frame must be (H, W, 3) uint8, got {image.shape} {image.dtype}")
        row[f"camera/{name}"] = image
    for name, value in step.stream_times.items():
        stream = name.replace("/", ".")
        check_name(stream, "stream name")
        row[f"stream_time/{stream}"] = np.float64(value)
    return row
