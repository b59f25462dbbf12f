"""Files that survive a crash: fsync of files and directory trees; files replaced whole (temp file, rename), so a
reader sees the old file or the new one, never half of either."""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np


def fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fsync_file(path)


def fsync_tree(root: Path) -> None:
    """fsync every file and directory under root; in parallel, since the journal commits them together."""
    files, directories = [], []
    for directory, _dirs, names in os.walk(root):
        files.extend(Path(directory) / name for name in names)
        directories.append(Path(directory))
    with ThreadPoolExecutor(max_workers=16) as pool:
        list(pool.map(fsync_file, files))
        list(pool.map(fsync_dir, directories))


@contextlib.contextmanager
def replacing(path: Path, one_writer: bool = False) -> Iterator[Path]:
    """A temporary path beside `path` that replaces it when the block ends (and is removed if the block raises).
    It keeps `path`'s suffix (matplotlib's savefig and the MP4 encoder pick the format by it) and names the process,
    so two processes writing one file (two experiment runs side by side publishing one report) never write into one
    temporary. A file only one writer at a time makes (`one_writer`: a checkpoint, a task's output that a redelivered
    task writes again) takes a fixed temporary instead: one a killed writer left is overwritten by the next, not
    left beside the file for good."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}{'' if one_writer else f'.{os.getpid()}'}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: Path, text: str, one_writer: bool = False) -> None:
    with replacing(path, one_writer) as tmp:
        tmp.write_text(text)


def write_json_atomic(path: Path, payload: dict, fsync: bool = True) -> None:
    """An episode's own JSON (meta, progress), written by its one recorder, fsynced unless told not to."""
    with replacing(path, one_writer=True) as tmp, open(tmp, "w") as handle:
        json.dump(payload, handle, indent=1, default=_json_default)
        handle.flush()
        if fsync:
            os.fsync(handle.fileno())
    if fsync:
        fsync_dir(path.parent)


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
