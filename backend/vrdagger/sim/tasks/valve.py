"""Valve: turn a wall-mounted valve wheel (revolute joint) counter-clockwise by a quarter turn.

Initial state: the valve mount (mocap) slides on the wall, +-4 cm (default) or +-12 cm / +-10 cm (hard) in
y / z, and +-1 / +-2 cm off the wall; the wheel starts at a uniform angle; the wrist starts perturbed.
Goal: theta - theta_0 >= pi/2 (task); theta - theta_0 >= pi/6 (subtask "partial rotation").
"""

from __future__ import annotations

import mujoco
import numpy as np

from vrdagger.sim.tasks.base import StateView, Task

GOAL_ANGLE = np.pi / 2
PARTIAL_ANGLE = np.pi / 6
NOMINAL_MOUNT = np.array([0.60, 0.0, 1.0])
MOUNT_QUAT = np.array([0.5, 0.5, -0.5, -0.5])  # local x = -y world, y = +z, z = -x (towards the operator)
WHEEL_OFFSET = 0.09  # wheel plane along the mount's +z
N_SPOKES = 3


class ValveTask(Task):
    name = "valve"
    mjcf = "valve.xml"
    n_params = 2  # theta_0, goal rotation
    subtask_name = "partial_rotation"
    description = "Turn a wall-mounted valve wheel counter-clockwise by 90 degrees"
    start_pos = (0.22, 0.0, 1.0)
    start_quat = (1.0, 0.0, 0.0, 0.0)
    workspace_lo = (-0.2, -0.6, 0.5)
    workspace_hi = (0.58, 0.6, 1.6)
    placement = {"default": (0.01, 0.04, 0.04), "hard": (0.02, 0.12, 0.10)}

    def bind(self, model: mujoco.MjModel) -> None:
        joint = model.joint("valve_joint")
        self.valve_qpos = int(joint.qposadr[0])
        self.valve_dof = int(joint.dofadr[0])
        self.mount_mocap = int(model.body("valve_mount").mocapid[0])
        self._bound = True

    def sample(self, rng, difficulty, model, data) -> np.ndarray:
        dx, dy, dz = self.placement[difficulty]
        data.mocap_pos[self.mount_mocap] = NOMINAL_MOUNT + rng.uniform(-1, 1, 3) * np.array([dx, dy, dz])
        data.mocap_quat[self.mount_mocap] = MOUNT_QUAT
        theta0 = rng.uniform(0, 2 * np.pi / N_SPOKES)
        data.qpos[self.valve_qpos] = theta0
        return np.array([theta0, GOAL_ANGLE])

    @property
    def privileged_layout(self) -> dict[str, int]:
        return {"rotation": 1, "angle": 1, "velocity": 1, "goal": 1, "mount_pos": 3, "mount_quat": 4}

    def privileged(self, s: StateView) -> np.ndarray:
        p = s.params(self.n_params)
        angle = s.qpos[:, self.valve_qpos]
        return np.concatenate(
            [
                (angle - p[:, 0])[:, None],
                angle[:, None],
                s.qvel[:, self.valve_dof][:, None],
                p[:, 1:2],
                s.mocap_pos[:, self.mount_mocap],
                s.mocap_quat[:, self.mount_mocap],
            ],
            axis=1,
        )

    def rotation(self, s: StateView) -> np.ndarray:
        return s.qpos[:, self.valve_qpos] - s.params(self.n_params)[:, 0]

    def success(self, s: StateView) -> np.ndarray:
        return self.rotation(s) >= s.params(self.n_params)[:, 1]

    def subtask(self, s: StateView) -> np.ndarray:
        return self.rotation(s) >= PARTIAL_ANGLE

    def approach_body(self, s: StateView) -> str:
        return "valve_wheel"

    def progress(self, s: StateView) -> np.ndarray:
        return np.clip(self.rotation(s) / s.params(self.n_params)[:, 1], 0.0, 1.0)
