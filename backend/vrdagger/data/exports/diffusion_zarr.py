"""Diffusion Policy ReplayBuffer (zarr): the layout `diffusion_policy.common.replay_buffer.ReplayBuffer` opens.

<name>.zarr/            zarr format 2 (Diffusion Policy pins zarr 2.x, which cannot read format 3)
  data/action           (N, A) float32   joint targets then end-effector deltas
  data/state            (N, P) float32   proprioception
  data/keypoints        (N, 25, 7) float32  raw human hand keypoints (NaN on policy steps)
  data/sim_state        (N, S) float64   exact MuJoCo state (mjSTATE_INTEGRATION)
  data/timestamp        (N,) float64     the recording's shared clock
  data/is_human         (N,) bool
  data/<camera>         (N, H, W, 3) uint8
  meta/episode_ends     (E,) int64       cumulative end index of each episode
attrs: fps, episode ids, kinds, success (vrdagger additions; Diffusion Policy ignores attrs)
"""

from __future__ import annotations

from pathlib import Path

import numcodecs
import numpy as np
import zarr

from vrdagger.data.exports.common import Progress, Selection, iterate

IMAGE_CHUNK = 128  # frames per image chunk (Diffusion Policy's own datasets use small chunks too)


def write(selection: Selection, out: Path, *, progress: Progress | None = None) -> Path:
    total = selection.total_frames
    root = zarr.open_group(str(out), mode="w", zarr_format=2)
    data = root.require_group("data")
    meta = root.require_group("meta")
    fast = numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE)
    images = numcodecs.Blosc(cname="lz4", clevel=1, shuffle=numcodecs.Blosc.NOSHUFFLE)

    def array(name: str, shape: tuple, dtype: str, chunk: int, compressor) -> zarr.Array:
        return data.create_array(
            name, shape=(total, *shape), chunks=(min(chunk, max(total, 1)), *shape), dtype=dtype, compressors=compressor
        )

    low_chunk = 4096
    arrays = {
        "action": array("action", (selection.action_dim,), "float32", low_chunk, fast),
        "state": array("state", (selection.state_dim,), "float32", low_chunk, fast),
        "keypoints": array("keypoints", (25, 7), "float32", low_chunk, fast),
        "sim_state": array("sim_state", (selection.sim_state_dim,), "float64", low_chunk, fast),
        "timestamp": array("timestamp", (), "float64", low_chunk, fast),
        "is_human": array("is_human", (), "bool", low_chunk, fast),
    }
    for camera, shape in selection.cameras.items():
        arrays[camera] = array(camera, shape, "uint8", IMAGE_CHUNK, images)
    ends = []
    # buffer whole chunks so every chunk is written once (zarr rewrites a chunk touched by two writes)
    pending: dict[str, list[np.ndarray]] = {name: [] for name in arrays}
    written = {name: 0 for name in arrays}

    def drain(name: str, final: bool) -> None:
        if not pending[name]:
            return
        block = np.concatenate(pending[name])
        chunk = arrays[name].chunks[0]
        usable = len(block) if final else (len(block) // chunk) * chunk
        if usable:
            start = written[name]
            arrays[name][start : start + usable] = block[:usable]
            written[name] += usable
        pending[name] = [block[usable:]] if usable < len(block) else []

    position = 0
    for _index, episode in iterate(selection, progress):
        values = {
            "action": episode.action(),
            "state": episode.state(),
            "keypoints": episode.keypoints(),
            "sim_state": episode.read("sim_state"),
            "timestamp": episode.read("t"),
            "is_human": episode.is_human(),
        }
        for camera in selection.cameras:
            values[camera] = episode.read(f"camera/{camera}")
        for name, value in values.items():
            pending[name].append(value)
            drain(name, final=False)
        position += episode.length
        ends.append(position)
    for name in arrays:
        drain(name, final=True)
    meta.create_array("episode_ends", data=np.asarray(ends, dtype=np.int64), chunks=(max(len(ends), 1),))
    root.attrs.update(
        {
            "fps": selection.fps,
            "episode_ids": [e.info.id for e in selection.episodes],
            "kinds": [e.info.kind for e in selection.episodes],
            "success": [e.info.success for e in selection.episodes],
            "tasks": selection.tasks,
            "producer": "vrdagger",
        }
    )
    return out
