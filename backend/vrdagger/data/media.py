"""MP4 (H.264) through PyAV: review media for snippets and episodes, and the videos of LeRobot exports.

yuv420p H.264 is what every browser (and the Quest Browser) plays and what LeRobot's decoders read. Frames with
odd sizes are padded by one pixel (H.264 4:2:0 needs even sizes). Files are written to a temporary name and
renamed, so a reader never sees half a video.
"""

from __future__ import annotations

import contextlib
import os
from fractions import Fraction
from pathlib import Path

import av
import numpy as np

from vrdagger.data.paths import check_name
from vrdagger.data.store import EpisodeStore


class Mp4Writer:
    """An H.264 yuv420p MP4 written frame batch by frame batch; the file appears (renamed) on close()."""

    def __init__(
        self,
        path: Path,
        fps: float,
        width: int,
        height: int,
        *,
        crf: int = 20,
        preset: str = "veryfast",
        gop: int | None = None,
    ):
        self.path = path
        self.width, self.height = width + width % 2, height + height % 2
        path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = path.with_name(f".{path.name}.tmp.mp4")
        self.container = av.open(str(self.tmp), mode="w")
        self.stream = self.container.add_stream("libx264", rate=Fraction(fps).limit_denominator(1001))
        self.stream.width, self.stream.height = self.width, self.height
        self.stream.pix_fmt = "yuv420p"
        self.stream.options = {"crf": str(crf), "preset": preset, "g": str(gop or 2 * round(fps))}
        self.stream.thread_count = 1
        self.frames = 0

    def write(self, frames: np.ndarray) -> None:
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
            raise ValueError(f"frames must be (T, H, W, 3) uint8, got {frames.shape} {frames.dtype}")
        pad_h, pad_w = self.height - frames.shape[1], self.width - frames.shape[2]
        if pad_h or pad_w:
            frames = np.pad(frames, ((0, 0), (0, pad_h), (0, pad_w), (0, 0)), mode="edge")
        for frame in frames:
            for packet in self.stream.encode(av.VideoFrame.from_ndarray(frame, format="rgb24")):
                self.container.mux(packet)
        self.frames += len(frames)

    def size_bytes(self) -> int:
        return self.tmp.stat().st_size

    def close(self) -> Path:
        for packet in self.stream.encode():
            self.container.mux(packet)
        self.container.close()
        os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        with contextlib.suppress(Exception):
            self.container.close()
        self.tmp.unlink(missing_ok=True)


def encode_mp4(frames: np.ndarray, path: Path, fps: float, **options) -> Path:
    """Write (T, H, W, 3) uint8 frames as H.264 yuv420p MP4 at `fps`."""
    frames = np.asarray(frames)
    if frames.ndim != 4:
        raise ValueError(f"frames must be (T, H, W, 3) uint8, got {frames.shape} {frames.dtype}")
    writer = Mp4Writer(path, fps, frames.shape[2], frames.shape[1], **options)
    try:
        writer.write(frames)
    except BaseException:
        writer.abort()
        raise
    return writer.close()


def decode_mp4(path: Path) -> np.ndarray:
    """All frames of an MP4 as (T, H, W, 3) uint8."""
    with av.open(str(path)) as container:
        frames = [frame.to_ndarray(format="rgb24") for frame in container.decode(video=0)]
    return np.stack(frames) if frames else np.zeros((0, 0, 0, 3), np.uint8)


def episode_media(
    store: EpisodeStore, episode_id: str, camera: str, start: int | None = None, stop: int | None = None
) -> Path:
    """The MP4 of one camera of an episode, steps [start, stop) (cached under DATA_DIR/media/<id>/)."""
    check_name(camera, "camera name")
    reader = store.open(episode_id)
    if camera not in reader.cameras:
        raise KeyError(f"episode {episode_id} has no camera {camera!r} (has {reader.cameras})")
    start = max(0, start or 0)
    stop = reader.n_steps if stop is None else min(stop, reader.n_steps)
    if stop <= start:
        raise ValueError(f"empty range of steps [{start}, {stop}) (the episode has {reader.n_steps})")
    path = store.media_root / episode_id / f"{camera}-{start}-{stop}.mp4"
    if not path.exists():
        encode_mp4(reader.camera(camera, start, stop), path, float(reader.meta.get("control_hz", 30.0)))
    return path


def snippet_media(
    store: EpisodeStore, episode_id: str, camera: str, centre_step: int, window_steps: int
) -> tuple[Path, str]:
    """The review clip of a snippet: `window_steps` steps centred on `centre_step`. Returns the file and its
    path relative to DATA_DIR (for Snippet.media_path)."""
    half = window_steps // 2
    start = max(0, centre_step - half)
    path = episode_media(store, episode_id, camera, start, start + window_steps)
    return path, str(path.relative_to(store.data_dir))
