"""Observations of the environment (see vrdagger.sim.env for their layout): one simulation's or a batch's."""

from __future__ import annotations

import mujoco
import numpy as np

from vrdagger.sim import assembly as asm
from vrdagger.sim.tasks import Task
from vrdagger.sim.tasks.base import StateView


def ee_pose9(free: np.ndarray) -> np.ndarray:
    """Free-joint qpos (7,) -> (9,) position and 6D rotation (first two columns of R), via mju_quat2Mat."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, free[3:7])
    return np.concatenate([free[:3], mat[0::3], mat[1::3]])


def observe_batch(index: asm.SceneIndex, task: Task, s: StateView) -> dict[str, np.ndarray]:
    """Observations of B simulations at once (arrays (B, ...)), the same numbers as `VRDaggerEnv.observe`."""
    free = s.qpos[:, index.free_qpos : index.free_qpos + 7]
    return {
        "hand_qpos": s.qpos[:, index.hand_qpos].copy(),
        "ee_pose": np.array([ee_pose9(f) for f in free]).reshape(len(free), 9),
        "privileged": task.privileged(s),
        "fingertip_force": s.sensordata[:, index.touch_adr].copy(),
        "time": s.time[:, None].copy(),
    }
