"""LeRobot dataset v3.0 (the layout `lerobot.datasets.LeRobotDataset` reads; docs/dataset.md).

    meta/info.json                       codebase_version "v3.0", fps, features, path templates, totals
    meta/stats.json                      per feature: min / max / mean / std / count
    meta/tasks.parquet                   task (pandas index) -> task_index
    meta/episodes/chunk-000/file-000.parquet   one row per episode: length, tasks, data and video locations,
                                         dataset_from_index / dataset_to_index, per-episode stats
    data/chunk-000/file-000.parquet      one row per frame, many episodes per file
    videos/<key>/chunk-000/file-000.mp4  many episodes per file, episode k at [from_timestamp, to_timestamp)

Frame timestamps are frame_index / fps (LeRobot checks this); the recording's own clock travels as
observation.clock_time, and which steps were human as is_human / segment_index.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from vrdagger.data.exports.common import (
    Progress,
    Selection,
    image_stats,
    iterate,
    merge_stats,
    numeric_stats,
)
from vrdagger.data.media import Mp4Writer

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000
DATA_FILE_MB = 100
VIDEO_FILE_MB = 200
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"


def _vector(dtype: str, width: int, names: list[str] | None = None) -> dict:
    return {"dtype": dtype, "shape": [width], "names": names}


def features(selection: Selection) -> dict[str, dict]:
    joints = selection.joint_names
    action_names = [f"{name}.target" for name in joints] if joints else []
    ee_width = selection.action_dim - len(action_names)
    action_names = action_names + [f"ee_delta.{i}" for i in range(ee_width)] if joints else None
    out = {
        "observation.state": _vector("float32", selection.state_dim),
        "action": _vector("float32", selection.action_dim, action_names),
        "observation.human_keypoints": _vector(
            "float32", 25 * 7, [f"joint{j}.{c}" for j in range(25) for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]
        ),
        "observation.sim_state": _vector("float64", selection.sim_state_dim),
        "observation.clock_time": _vector("float64", 1),
        "observation.sim_time": _vector("float64", 1),
        "is_human": _vector("bool", 1),
        "segment_index": _vector("int64", 1),
    }
    for camera, (height, width, channels) in selection.cameras.items():
        out[f"observation.images.{camera}"] = {
            "dtype": "video",
            "shape": [height, width, channels],
            "names": ["height", "width", "channels"],
            "info": {
                "video.height": height,
                "video.width": width,
                "video.codec": "h264",
                "video.pix_fmt": "yuv420p",
                "video.is_depth_map": False,
                "video.fps": selection.fps,
                "video.channels": channels,
                "has_audio": False,
            },
        }
    for name in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        out[name] = _vector("float32" if name == "timestamp" else "int64", 1)
    return out


_ARROW = {"float32": pa.float32(), "float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_()}


def _arrow_type(spec: dict) -> pa.DataType:
    scalar = _ARROW[spec["dtype"]]
    return scalar if spec["shape"] == [1] else pa.list_(scalar, spec["shape"][0])


def _column(values: np.ndarray, dtype: str, width: int) -> pa.Array:
    """Scalars as plain columns, vectors as fixed-size lists (HF datasets List(Value, length=n))."""
    if width == 1 and values.ndim == 1:
        return pa.array(values, type=_ARROW[dtype])
    flat = pa.array(np.ascontiguousarray(values).reshape(-1), type=_ARROW[dtype])
    return pa.FixedSizeListArray.from_arrays(flat, width)


def _hf_metadata(feats: dict[str, dict], columns: list[str]) -> bytes:
    """The schema metadata HF datasets writes, so `datasets` (and so LeRobot) get the exact feature types."""

    def hf(spec: dict) -> dict:
        value = {"dtype": spec["dtype"], "_type": "Value"}
        if spec["shape"] == [1]:
            return value
        return {"feature": value, "length": spec["shape"][0], "_type": "List"}

    return json.dumps({"info": {"features": {name: hf(feats[name]) for name in columns}}}).encode()


def _tasks_table(tasks: list[str]) -> pa.Table:
    """tasks.parquet as pandas writes a DataFrame indexed by task: LeRobot reads it with pandas."""
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "task": pa.array(tasks, pa.string())})
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [
            {
                "name": None,
                "field_name": None,
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": {"encoding": "UTF-8"},
            }
        ],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": None},
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.3",
    }
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})


def write(
    selection: Selection, out: Path, *, robot_type: str | None = None, progress: Progress | None = None, crf: int = 18
) -> Path:
    feats = features(selection)
    data_columns = [name for name, spec in feats.items() if spec["dtype"] != "video"]
    video_keys = [name for name, spec in feats.items() if spec["dtype"] == "video"]
    task_index = {task: i for i, task in enumerate(selection.tasks)}
    schema = pa.schema(
        [(name, _arrow_type(feats[name])) for name in data_columns],
        metadata={b"huggingface": _hf_metadata(feats, data_columns)},
    )

    data_file = [0, 0]  # chunk, file
    writer: pq.ParquetWriter | None = None
    videos: dict[str, Mp4Writer] = {}
    video_file = {key: [0, 0] for key in video_keys}
    global_index = 0
    episode_rows: list[dict] = []
    all_stats: dict[str, list] = {name: [] for name in feats if name not in ("task_index",)}

    def open_data() -> pq.ParquetWriter:
        path = out / DATA_PATH.format(chunk_index=data_file[0], file_index=data_file[1])
        path.parent.mkdir(parents=True, exist_ok=True)
        return pq.ParquetWriter(path, schema, compression="snappy")

    def open_video(key: str) -> Mp4Writer:
        chunk, file = video_file[key]
        height, width, _ = feats[key]["shape"]
        return Mp4Writer(
            out / VIDEO_PATH.format(video_key=key, chunk_index=chunk, file_index=file),
            selection.fps,
            width,
            height,
            crf=crf,
        )

    def advance(position: list[int]) -> None:
        position[1] += 1
        if position[1] >= CHUNKS_SIZE:
            position[0], position[1] = position[0] + 1, 0

    try:
        writer = open_data()
        written_bytes = 0
        for episode_index, episode in iterate(selection, progress):
            n = episode.length
            frame_index = np.arange(n, dtype=np.int64)
            values = {
                "observation.state": episode.state(),
                "action": episode.action(),
                "observation.human_keypoints": episode.keypoints().reshape(n, -1),
                "observation.sim_state": episode.read("sim_state"),
                "observation.clock_time": episode.read("t"),
                "observation.sim_time": episode.read("sim_time"),
                "is_human": episode.is_human(),
                "segment_index": episode.read("segment").astype(np.int64),
                "timestamp": (frame_index / selection.fps).astype(np.float32),
                "frame_index": frame_index,
                "episode_index": np.full(n, episode_index, np.int64),
                "index": np.arange(global_index, global_index + n, dtype=np.int64),
                "task_index": np.full(n, task_index[episode.info.task], np.int64),
            }
            if written_bytes > DATA_FILE_MB * 1024 * 1024:
                writer.close()
                advance(data_file)
                writer = open_data()
                written_bytes = 0
            table = pa.table(
                {name: _column(values[name], feats[name]["dtype"], feats[name]["shape"][0]) for name in data_columns},
                schema=schema,
            )
            writer.write_table(table)
            written_bytes += table.nbytes
            row = {
                "episode_index": episode_index,
                "tasks": [episode.info.task],
                "length": n,
                "data/chunk_index": data_file[0],
                "data/file_index": data_file[1],
                "dataset_from_index": global_index,
                "dataset_to_index": global_index + n,
            }
            for key in video_keys:
                frames = episode.read(f"camera/{key.removeprefix('observation.images.')}")
                if key in videos and videos[key].size_bytes() > VIDEO_FILE_MB * 1024 * 1024:
                    videos.pop(key).close()
                    advance(video_file[key])
                if key not in videos:
                    videos[key] = open_video(key)
                start = videos[key].frames / selection.fps
                videos[key].write(frames)
                row.update(
                    {
                        f"videos/{key}/chunk_index": video_file[key][0],
                        f"videos/{key}/file_index": video_file[key][1],
                        f"videos/{key}/from_timestamp": start,
                        f"videos/{key}/to_timestamp": start + n / selection.fps,
                    }
                )
                stats = image_stats(frames[:: max(1, n // 20)])
                all_stats[key].append(stats)
                for stat, value in stats.items():
                    row[f"stats/{key}/{stat}"] = value
            for name in data_columns:
                if name == "task_index":
                    continue
                column = values[name].reshape(n, -1).astype(np.float64)
                stats = numeric_stats(column)
                all_stats[name].append(stats)
                for stat, value in stats.items():
                    row[f"stats/{name}/{stat}"] = value
            row.update(
                {
                    "meta/episodes/chunk_index": 0,
                    "meta/episodes/file_index": 0,
                    "vrdagger/episode_id": episode.info.id,
                    "vrdagger/kind": episode.info.kind,
                    "vrdagger/success": episode.info.success,
                }
            )
            episode_rows.append(row)
            global_index += n
    except BaseException:
        for video in videos.values():
            video.abort()
        raise
    finally:
        if writer is not None:
            writer.close()
    for video in videos.values():
        video.close()

    episodes_path = out / EPISODES_PATH.format(chunk_index=0, file_index=0)
    episodes_path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(episode_rows), episodes_path)
    pq.write_table(_tasks_table(selection.tasks), out / "meta" / "tasks.parquet")
    stats = {name: merge_stats(parts) for name, parts in all_stats.items() if parts}
    (out / "meta" / "stats.json").write_text(json.dumps(stats, indent=1))
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": robot_type,
        "total_episodes": len(episode_rows),
        "total_frames": global_index,
        "total_tasks": len(selection.tasks),
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILE_MB,
        "video_files_size_in_mb": VIDEO_FILE_MB,
        "fps": int(selection.fps) if float(selection.fps).is_integer() else selection.fps,
        "splits": {"train": f"0:{len(episode_rows)}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH if video_keys else None,
        "features": feats,
    }
    (out / "meta" / "info.json").write_text(json.dumps(info, indent=4))
    return out
