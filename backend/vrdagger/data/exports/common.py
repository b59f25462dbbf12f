"""What every export shares: the selection, the masked per-step arrays of each episode, and the checks."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from vrdagger.data.database import Database
from vrdagger.data.episode_reader import EpisodeReader
from vrdagger.data.episodes import ExportFilter, select_episodes, training_mask
from vrdagger.data.models import Episode, Task
from vrdagger.data.step_record import MODES
from vrdagger.data.store import EpisodeStore

Progress = Callable[[int, int], None]

HUMAN = MODES.index("human")


class ExportError(ValueError):
    """The selection cannot be exported (and why)."""


class EmptySelection(ExportError):
    pass


@dataclass
class EpisodeInfo:
    """What an export needs from the database row (detached from the session)."""

    id: str
    kind: str
    task_id: str | None
    task: str
    embodiment_id: str | None
    success: bool | None
    round_id: str | None
    parent_episode_id: str | None
    difficulty: str
    seed: int | None


@dataclass
class ExportEpisode:
    info: EpisodeInfo
    reader: EpisodeReader
    mask: np.ndarray

    @property
    def length(self) -> int:
        return int(self.mask.sum())

    def read(self, name: str) -> np.ndarray:
        values = self.reader.read(name)
        return values if self.mask.all() else values[self.mask]

    def state(self) -> np.ndarray:
        return self.read("proprio").astype(np.float32)

    def action(self) -> np.ndarray:
        return np.concatenate([self.read("joint_targets"), self.read("ee_delta")], axis=1).astype(np.float32)

    def keypoints(self) -> np.ndarray:
        return self.read("keypoints").astype(np.float32)

    def is_human(self) -> np.ndarray:
        return self.read("mode") == HUMAN


@dataclass
class Selection:
    episodes: list[ExportEpisode]
    fps: float
    cameras: dict[str, tuple[int, int, int]]
    state_dim: int
    action_dim: int
    sim_state_dim: int
    joint_names: list[str]
    model_xml: str | None
    tasks: list[str]

    @property
    def total_frames(self) -> int:
        return sum(episode.length for episode in self.episodes)


def gather(store: EpisodeStore, database: Database, spec: ExportFilter) -> Selection:
    """Rows matching `spec`, opened in the store, masked, and checked to share one layout."""
    with database.session() as db:
        episodes = []
        for row in select_episodes(db, spec):
            if not store.exists(row.id):
                raise ExportError(f"episode {row.id} is in the database but not in the store")
            reader = store.open(row.id)
            mask = training_mask(row, reader)
            if mask.any():
                episodes.append(ExportEpisode(_info(db, row), reader, mask))
    if not episodes:
        raise EmptySelection(
            "the selection matches no episodes with steps to export "
            f"(filter: {spec.model_dump(exclude_defaults=True) or 'defaults'})"
        )
    first = episodes[0].reader
    layout = _layout(first)
    for episode in episodes[1:]:
        other = _layout(episode.reader)
        if other != layout:
            raise ExportError(
                f"episodes {first.id} and {episode.reader.id} have different layouts "
                f"({layout} vs {other}); export them separately (filter by task or embodiment)"
            )
    rates = {float(episode.reader.meta.get("control_hz", 30.0)) for episode in episodes}
    if len(rates) != 1:
        raise ExportError(f"episodes were recorded at different control rates {sorted(rates)}")
    tasks = sorted({episode.info.task for episode in episodes})
    return Selection(
        episodes=episodes,
        fps=rates.pop(),
        cameras=layout["cameras"],
        state_dim=layout["proprio"],
        action_dim=layout["joint_targets"] + layout["ee_delta"],
        sim_state_dim=layout["sim_state"],
        joint_names=list(first.meta.get("joint_names") or []),
        model_xml=first.meta.get("model_xml"),
        tasks=tasks,
    )


def _layout(reader: EpisodeReader) -> dict[str, Any]:
    schema = reader.schema
    width: dict[str, Any] = {
        name: int(np.prod(schema[name]["shape"])) if name in schema else 0
        for name in ("proprio", "joint_targets", "ee_delta", "sim_state")
    }
    width["cameras"] = {
        name.removeprefix("camera/"): tuple(spec["shape"])
        for name, spec in schema.items()
        if name.startswith("camera/")
    }
    return width


def _info(db: Session, row: Episode) -> EpisodeInfo:
    task = db.get(Task, row.task_id) if row.task_id else None
    text = (task.description or task.name) if task else (row.task_id or "default")
    return EpisodeInfo(
        id=row.id,
        kind=row.kind,
        task_id=row.task_id,
        task=text,
        embodiment_id=row.embodiment_id,
        success=row.success,
        round_id=row.round_id,
        parent_episode_id=row.parent_episode_id,
        difficulty=row.difficulty,
        seed=row.seed,
    )


def numeric_stats(values: np.ndarray) -> dict[str, list]:
    """min / max / mean / std / count over axis 0 (LeRobot's stats.json layout)."""
    values = values.astype(np.float64)
    return {
        "min": values.min(axis=0).tolist(),
        "max": values.max(axis=0).tolist(),
        "mean": values.mean(axis=0).tolist(),
        "std": values.std(axis=0).tolist(),
        "count": [len(values)],
    }


def image_stats(frames: np.ndarray) -> dict[str, list]:
    """Per-channel stats of (T, H, W, 3) uint8 frames, scaled to [0, 1], shaped (3, 1, 1) as LeRobot does."""
    scaled = frames.reshape(-1, 3).astype(np.float64) / 255.0
    shape = lambda v: [[[float(x)]] for x in v]  # noqa: E731
    return {
        "min": shape(scaled.min(axis=0)),
        "max": shape(scaled.max(axis=0)),
        "mean": shape(scaled.mean(axis=0)),
        "std": shape(scaled.std(axis=0)),
        "count": [len(frames)],
    }


def merge_stats(parts: list[dict[str, list]]) -> dict[str, list]:
    """Pool per-episode stats (parallel-axis formula for the variance)."""
    counts = np.array([part["count"][0] for part in parts], dtype=np.float64)
    means = np.stack([np.asarray(part["mean"], np.float64) for part in parts])
    stds = np.stack([np.asarray(part["std"], np.float64) for part in parts])
    weights = (counts / counts.sum()).reshape(-1, *([1] * (means.ndim - 1)))
    mean = (weights * means).sum(axis=0)
    variance = (weights * (stds**2 + (means - mean) ** 2)).sum(axis=0)
    return {
        "min": np.min(np.stack([np.asarray(p["min"]) for p in parts]), axis=0).tolist(),
        "max": np.max(np.stack([np.asarray(p["max"]) for p in parts]), axis=0).tolist(),
        "mean": mean.tolist(),
        "std": np.sqrt(variance).tolist(),
        "count": [int(counts.sum())],
    }


def iterate(selection: Selection, progress: Progress | None) -> Iterator[tuple[int, ExportEpisode]]:
    total = len(selection.episodes)
    for index, episode in enumerate(selection.episodes):
        yield index, episode
        if progress is not None:
            progress(index + 1, total)
