"""How the live session records: through the data package's `EpisodeRecorder`, or in memory (tests, benches).

The actor opens an episode lazily, at the first step that is actually recorded (a session that never gets
aligned leaves no empty episode), labels segments by who acts ("human" / "policy"), and finishes the episode
when the task succeeds, the time limit is reached, or the operator resets.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from vrdagger.data.store import StepRecord


class Recorder(Protocol):
    def append(self, step: StepRecord) -> int: ...
    def add_segment(self, actor: str, label: str = "", *, takeover_step: int | None = None,
                    notes: str = "") -> int: ...
    def finish(self, *, success: bool | None = None, **kwargs: Any) -> Any: ...
    def interrupt(self) -> Any: ...


RecorderFactory = Callable[[dict], Recorder]


@dataclass
class MemoryEpisode:
    meta: dict
    steps: list[StepRecord] = field(default_factory=list)
    segments: list[dict] = field(default_factory=list)
    status: str = "recording"
    success: bool | None = None


class MemoryRecorder:
    """Keeps episodes in a list (`episodes`); same calls as `EpisodeRecorder`."""

    def __init__(self, meta: dict, sink: list[MemoryEpisode]):
        self.episode = MemoryEpisode(meta)
        sink.append(self.episode)

    def append(self, step: StepRecord) -> int:
        if not self.episode.segments:
            self.add_segment("human" if step.mode == "human" else "policy")
        self.episode.steps.append(step)
        return len(self.episode.steps) - 1

    def add_segment(self, actor: str, label: str = "", *, takeover_step: int | None = None, notes: str = "") -> int:
        self.episode.segments.append({"actor": actor, "label": label, "start_step": len(self.episode.steps),
                                      "takeover_step": takeover_step})
        return len(self.episode.segments) - 1

    def finish(self, *, success: bool | None = None, status: str = "finalised", **kwargs: Any) -> MemoryEpisode:
        self.episode.status, self.episode.success = status, success
        return self.episode

    def interrupt(self) -> MemoryEpisode:
        return self.finish(status="interrupted")


def memory_recorder_factory(sink: list[MemoryEpisode]) -> RecorderFactory:
    return lambda meta: MemoryRecorder(meta, sink)


def store_recorder_factory(data_dir, database) -> RecorderFactory:
    """Record into the episode store under `data_dir` and the database (`vrdagger.data`)."""
    from vrdagger.data.recorder import EpisodeMeta, EpisodeRecorder
    from vrdagger.data.store import EpisodeStore

    store = EpisodeStore(data_dir) if not isinstance(data_dir, EpisodeStore) else data_dir
    fields = set(EpisodeMeta.__dataclass_fields__)

    def make(meta: dict) -> Recorder:
        meta = {k: v for k, v in meta.items() if k in fields}
        try:
            return EpisodeRecorder(store, database, EpisodeMeta(**meta))
        except Exception:  # noqa: BLE001 - a foreign key (task, operator...) with no row yet: keep them in extra
            keys = ("task_id", "scene_id", "embodiment_id", "operator_id", "session_id")
            extra = {**meta.get("extra", {}), **{k: meta.get(k) for k in keys}}
            return EpisodeRecorder(store, database, EpisodeMeta(**{**meta, **dict.fromkeys(keys), "extra": extra}))

    return make
