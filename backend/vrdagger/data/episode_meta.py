"""EpisodeMeta: what an episode is (kind, task, operator, round, parent rollout, cameras, ...), checked before
its recording starts; `ROW_FIELDS` are those of its fields that are columns of its database row."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from vrdagger.data.models import DIFFICULTIES, EPISODE_KINDS
from vrdagger.data.paths import check_name


@dataclass
class EpisodeMeta:
    kind: str
    task_id: str | None = None
    scene_id: str | None = None
    embodiment_id: str | None = None
    operator_id: str | None = None
    session_id: str | None = None
    round_id: str | None = None
    checkpoint_id: str | None = None
    parent_episode_id: str | None = None
    takeover_step: int | None = None
    difficulty: str = "default"
    seed: int | None = None
    control_hz: float = 30.0
    sim_state_spec: int | None = None  # the mjtState bit mask of sim_state (mjSTATE_INTEGRATION)
    sim_signature: str | None = None  # names the compiled model the states fit
    model_xml: str | None = None  # the MJCF of the scene as simulated (robomimic export carries it)
    joint_names: list[str] = field(default_factory=list)
    cameras: dict[str, tuple[int, int]] = field(default_factory=dict)  # name -> (height, width)
    notes: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> None:
        if self.kind not in EPISODE_KINDS:
            raise ValueError(f"unknown episode kind {self.kind!r} (one of {', '.join(EPISODE_KINDS)})")
        if self.difficulty not in DIFFICULTIES:
            raise ValueError(f"unknown difficulty {self.difficulty!r} (one of {', '.join(DIFFICULTIES)})")
        for name, size in self.cameras.items():
            check_name(name, "camera name")
            if len(size) != 2 or min(size) < 1:
                raise ValueError(f"camera {name!r}: size must be (height, width)")
        if self.control_hz <= 0:
            raise ValueError("control_hz must be positive")
        if self.kind in ("correction", "hil_correction") and self.parent_episode_id is None:
            raise ValueError(f"a {self.kind} needs parent_episode_id (the rollout it corrects)")


ROW_FIELDS = (
    "kind",
    "task_id",
    "scene_id",
    "embodiment_id",
    "operator_id",
    "session_id",
    "round_id",
    "checkpoint_id",
    "parent_episode_id",
    "takeover_step",
    "difficulty",
    "seed",
    "control_hz",
    "notes",
)
