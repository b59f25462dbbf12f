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

Crash safety (`EpisodeWriter`, vrdagger.data.episode_writer): steps are written a chunk at a time, each chunk
counted by the commit marker progress.json only once it is on disk, and a finished recording is renamed out of
.recording in one step; `salvage()` turns an abandoned recording into a readable interrupted episode of exactly
its committed steps.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Unpack

import numpy as np
import zarr

from vrdagger.data.durable_files import read_json
from vrdagger.data.episode_finalisation import clamp_segments, finish_directory
from vrdagger.data.episode_reader import EpisodeReader
from vrdagger.data.episode_writer import STAGING_PREFIX, EpisodeWriter, WriterOptions
from vrdagger.data.paths import check_episode_id, inside
from vrdagger.data.store_errors import EpisodeNotFound
from vrdagger.data.zarr_arrays import member_array, truncate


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
    def create(self, episode_id: str, meta: dict, **options: Unpack[WriterOptions]) -> EpisodeWriter:
        return EpisodeWriter(self, episode_id, meta, **options)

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
                truncate(directory, member_array(group, name), name, committed, chunk_steps)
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
        final["segments"] = clamp_segments(progress.get("segments", final["segments"]), committed)
        finish_directory(self, episode_id, directory, final)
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
