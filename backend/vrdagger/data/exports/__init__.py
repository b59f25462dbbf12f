"""Exports to the formats people train with: LeRobot v3, Diffusion Policy zarr, robomimic HDF5.

`export(store, database, format, spec, out_dir)` writes one format into a fresh directory and returns the
path of what it wrote (a directory for LeRobot and zarr, a file for HDF5). docs/dataset.md has each layout.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Literal

from vrdagger.data.database import Database
from vrdagger.data.episodes import ExportFilter
from vrdagger.data.exports import diffusion_zarr, lerobot, robomimic
from vrdagger.data.exports.common import EmptySelection, ExportError, Progress, Selection, gather
from vrdagger.data.store import EpisodeStore

Format = Literal["lerobot", "diffusion_zarr", "robomimic"]
FORMATS: dict[str, str] = {
    "lerobot": "LeRobot dataset v3.0: parquet + MP4 + meta JSON (directory)",
    "diffusion_zarr": "Diffusion Policy ReplayBuffer: zarr group with data/<key> and meta/episode_ends",
    "robomimic": "robomimic-style HDF5 with per-step simulator states and the model XML",
}
__all__ = ["FORMATS", "EmptySelection", "ExportError", "Format", "Selection", "export", "gather"]


def export(
    store: EpisodeStore,
    database: Database,
    format: str,
    spec: ExportFilter,
    out_dir: Path,
    *,
    name: str = "dataset",
    progress: Progress | None = None,
) -> Path:
    if format not in FORMATS:
        raise ExportError(f"unknown format {format!r} (one of {', '.join(FORMATS)})")
    selection = gather(store, database, spec)
    out_dir.mkdir(parents=True, exist_ok=True)
    if format == "lerobot":
        target = out_dir / name
        robot = selection.episodes[0].info.embodiment_id
        writer = lambda: lerobot.write(selection, target, progress=progress, robot_type=robot)  # noqa: E731
    elif format == "diffusion_zarr":
        target = out_dir / f"{name}.zarr"
        writer = lambda: diffusion_zarr.write(selection, target, progress=progress)  # noqa: E731
    else:
        target = out_dir / f"{name}.hdf5"
        writer = lambda: robomimic.write(selection, target, progress=progress)  # noqa: E731
    if target.exists():
        raise ExportError(f"{target} already exists")
    try:
        return writer()
    except BaseException:
        if target.is_dir():
            shutil.rmtree(target, ignore_errors=True)
        else:
            target.unlink(missing_ok=True)
        raise
