"""An episode's record in MjData, shared by the single and the batched environment: the initial state of
(seed, difficulty), and the success / subtask flags latched into userdata with their first times."""

from __future__ import annotations

import mujoco
import numpy as np

from vrdagger.sim import assembly as asm
from vrdagger.sim.embodiment import EmbodimentSpec
from vrdagger.sim.tasks import Task


def reset_state(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    index: asm.SceneIndex,
    task: Task,
    embodiment: EmbodimentSpec,
    seed: int,
    difficulty: str,
) -> None:
    """Write the initial state of episode (seed, difficulty) into `data` (shared by the batched env)."""
    rng = np.random.default_rng(seed)
    mujoco.mj_resetData(model, data)
    params = task.sample(rng, difficulty, model, data)
    pos, quat = task.sample_hand_start(rng, difficulty)
    data.qpos[index.free_qpos : index.free_qpos + 3] = pos
    data.qpos[index.free_qpos + 3 : index.free_qpos + 7] = quat
    data.mocap_pos[index.mocap] = pos
    data.mocap_quat[index.mocap] = quat
    default = np.clip(embodiment.default_pose, index.ctrl_lo, index.ctrl_hi)
    data.qpos[index.hand_qpos] = default
    data.ctrl[index.actuators] = default
    data.userdata[:] = 0.0
    data.userdata[asm.USERDATA_SUCCESS_TIME] = -1.0
    data.userdata[asm.USERDATA_SUBTASK_TIME] = -1.0
    data.userdata[asm.USERDATA_DIFFICULTY] = 1.0 if difficulty == "hard" else 0.0
    data.userdata[asm.USERDATA_SEED] = float(seed)
    data.userdata[asm.USERDATA_PARAMS : asm.USERDATA_PARAMS + task.n_params] = params
    mujoco.mj_forward(model, data)


def update_latches(userdata: np.ndarray, success: np.ndarray, subtask: np.ndarray, time: np.ndarray) -> None:
    """Latch success / subtask flags and their first times into userdata rows (B, nuserdata), in place."""
    new_success = success & (userdata[:, asm.USERDATA_SUCCESS] < 0.5)
    userdata[new_success, asm.USERDATA_SUCCESS] = 1.0
    userdata[new_success, asm.USERDATA_SUCCESS_TIME] = time[new_success]
    new_sub = (subtask | success) & (userdata[:, asm.USERDATA_SUBTASK] < 0.5)
    userdata[new_sub, asm.USERDATA_SUBTASK] = 1.0
    userdata[new_sub, asm.USERDATA_SUBTASK_TIME] = time[new_sub]
