"""Steps one scene in real time and reads out the world pose of every body (what the POSES stream carries)."""

from __future__ import annotations

import mujoco
import numpy as np

from vrdagger.sim.scenes import compiled_model, get_scene


class SceneStepper:
    """One MjData on a shared compiled model. `advance_to(t)` steps physics until sim time reaches t."""

    def __init__(self, scene_id: str):
        self.scene_id = scene_id
        self.model = compiled_model(scene_id)
        self.data = mujoco.MjData(self.model)
        entry = get_scene(scene_id)
        self.motion = entry.motion(self.model) if entry.motion else None
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def advance_to(self, sim_time: float, max_steps: int = 500) -> int:
        """Step until `sim_time`; at most `max_steps` so a stalled process catches up gradually, not at once."""
        steps = 0
        while self.data.time + 0.5 * self.model.opt.timestep < sim_time and steps < max_steps:
            if self.motion is not None:
                self.motion.apply(self.data)
            mujoco.mj_step(self.model, self.data)
            steps += 1
        return steps

    def body_poses(self) -> np.ndarray:
        """(nbody, 7) float32: world position and quaternion (w, x, y, z) of each body, in body id order."""
        return np.concatenate([self.data.xpos, self.data.xquat], axis=1).astype(np.float32)
