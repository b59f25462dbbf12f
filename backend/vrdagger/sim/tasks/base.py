"""Task interface: scene file, initial-state distributions, privileged state, success and subtask success.

A task never holds per-episode state of its own: everything that varies by episode (object placement, fixture
poses, the target drawer or burner, the valve's start angle) lives in the MuJoCo state, in qpos, mocap poses and
userdata (`vrdagger.sim.assembly.USERDATA_*`). So `get_state`/`set_state` restore an episode exactly and the same
task object serves many batched simulations. Every evaluation function takes a `StateView` whose arrays have a
leading batch dimension (B, ...) and returns arrays with that leading dimension.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from vrdagger.sim.assembly import USERDATA_PARAMS
from vrdagger.sim.paths import tasks_dir

DIFFICULTIES = ("default", "hard")


def check_difficulty(difficulty: str) -> str:
    if difficulty not in DIFFICULTIES:
        raise ValueError(f"difficulty must be one of {DIFFICULTIES}, got {difficulty!r}")
    return difficulty


@dataclass
class StateView:
    """Batched views of the state a task reads: every array is (B, ...)."""

    qpos: np.ndarray
    qvel: np.ndarray
    mocap_pos: np.ndarray  # (B, nmocap, 3)
    mocap_quat: np.ndarray  # (B, nmocap, 4)
    userdata: np.ndarray
    sensordata: np.ndarray
    time: np.ndarray  # (B,)

    @classmethod
    def of(cls, data: mujoco.MjData) -> StateView:
        return cls(
            data.qpos[None],
            data.qvel[None],
            data.mocap_pos[None],
            data.mocap_quat[None],
            data.userdata[None],
            data.sensordata[None],
            np.array([data.time]),
        )

    def params(self, n: int) -> np.ndarray:
        return self.userdata[:, USERDATA_PARAMS : USERDATA_PARAMS + n]


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


class Task(ABC):
    """One manipulation task. Subclasses set the class attributes and implement the abstract methods."""

    name: ClassVar[str]
    mjcf: ClassVar[str]  # file name under assets/tasks
    n_params: ClassVar[int] = 0
    subtask_name: ClassVar[str] = "subtask"
    description: ClassVar[str] = ""
    # nominal wrist start pose (world) and its per-difficulty perturbation (uniform, metres / radians)
    start_pos: ClassVar[tuple[float, float, float]] = (0.15, 0.0, 1.0)
    start_quat: ClassVar[tuple[float, float, float, float]] = (1.0, 0.0, 0.0, 0.0)
    start_pos_noise: ClassVar[dict[str, float]] = {"default": 0.02, "hard": 0.06}
    start_rot_noise: ClassVar[dict[str, float]] = {"default": 0.10, "hard": 0.30}
    # the wrist target is clipped into this box (world, metres)
    workspace_lo: ClassVar[tuple[float, float, float]] = (-0.3, -0.6, 0.3)
    workspace_hi: ClassVar[tuple[float, float, float]] = (0.9, 0.6, 1.6)

    def __init__(self) -> None:
        self._bound = False
        self.range_scale: dict[str, float] = {}  # difficulty -> scale of its ranges (`ranges.apply_overlay`)

    # ---- scene ---------------------------------------------------------------------------------------------
    @classmethod
    def mjcf_path(cls):
        return tasks_dir() / cls.mjcf

    def hand_start_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.start_pos, dtype=float), np.array(self.start_quat, dtype=float)

    def contact_sensors(self) -> list[tuple[str, mujoco.mjtObj, str]]:
        """(sensor name, reference object type, reference name): contact sensors hand subtree <-> object."""
        return []

    @abstractmethod
    def bind(self, model: mujoco.MjModel) -> None:
        """Look up the ids this task reads, once per compiled model."""

    # ---- episodes ------------------------------------------------------------------------------------------
    @abstractmethod
    def sample(
        self, rng: np.random.Generator, difficulty: str, model: mujoco.MjModel, data: mujoco.MjData
    ) -> np.ndarray:
        """Write a sampled initial object state into `data` (qpos, mocap); return the task parameters."""

    # ---- evaluation (batched) ------------------------------------------------------------------------------
    @property
    @abstractmethod
    def privileged_layout(self) -> dict[str, int]:
        """Names and sizes of the privileged object state vector's fields, in order."""

    @abstractmethod
    def privileged(self, s: StateView) -> np.ndarray:
        """(B, k) privileged object state, laid out as `privileged_layout`."""

    @abstractmethod
    def success(self, s: StateView) -> np.ndarray:
        """(B,) bool: the task's goal holds in this state."""

    @abstractmethod
    def subtask(self, s: StateView) -> np.ndarray:
        """(B,) bool: the subtask's condition holds in this state."""

    @abstractmethod
    def approach_body(self, s: StateView) -> str:
        """The body the hand reaches for first (in the one state of `s`): a person watching a purposeful reach
        sees progress before the task's own measure moves."""

    @abstractmethod
    def progress(self, s: StateView) -> np.ndarray:
        """(B,) float in [0, 1]: how far towards the goal the scene is, as a person watching it would judge
        (1 at the goal). The simulated supervisor reads it to see where a rollout stalls."""

    def unpack(self, privileged: np.ndarray) -> dict[str, np.ndarray]:
        """Split a privileged vector (..., k) into its named fields."""
        out, i = {}, 0
        for key, size in self.privileged_layout.items():
            out[key] = privileged[..., i : i + size]
            i += size
        return out

    @property
    def privileged_dim(self) -> int:
        return sum(self.privileged_layout.values())

    # ---- helpers -------------------------------------------------------------------------------------------
    def sample_hand_start(self, rng: np.random.Generator, difficulty: str) -> tuple[np.ndarray, np.ndarray]:
        """Nominal start pose perturbed by a uniform offset and a rotation of uniform axis and angle."""
        from vrdagger.geometry.rotations import axis_angle_to_mat, mat_to_quat, quat_to_mat

        pos, quat = self.hand_start_pose()
        pos = pos + rng.uniform(-1, 1, 3) * self.start_pos_noise[difficulty]
        axis = rng.normal(size=3)
        angle = rng.uniform(0, self.start_rot_noise[difficulty])
        rot = axis_angle_to_mat(axis, angle) @ quat_to_mat(quat)
        return pos, mat_to_quat(rot)
