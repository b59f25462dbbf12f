"""The last step of every episode's recording, whether it ended (`EpisodeWriter.close`) or was salvaged
(`EpisodeStore.salvage`): segments clamped to the steps on disk, then meta.json, fsync, rename out of .recording."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import TYPE_CHECKING

from vrdagger.data.durable_files import fsync_dir, fsync_tree, write_json_atomic
from vrdagger.data.store_errors import StoreError

if TYPE_CHECKING:
    from vrdagger.data.store import EpisodeStore


def clamp_segments(segments: list[dict], n_steps: int) -> list[dict]:
    kept = []
    for segment in segments:
        if segment["start_step"] >= n_steps and n_steps > 0:
            continue
        end = segment.get("end_step")
        kept.append({**segment, "end_step": n_steps if end is None else min(end, n_steps)})
    return kept


def finish_directory(store: EpisodeStore, episode_id: str, directory: Path, final_meta: dict) -> None:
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
    fsync_dir(target.parent)
    fsync_dir(directory.parent)
