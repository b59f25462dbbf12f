"""Drawer: pull open the target drawer of a three-drawer cabinet (prismatic joints).

Initial state: the cabinet (mocap) is placed +-3/5 cm (x/y) and yawed +-0.10 rad (default), or +-6/15 cm and
+-0.30 rad (hard); the target drawer is uniform over the three; the wrist starts perturbed.
Goal: the target drawer's opening >= 0.15 m (task); the hand touches the target drawer's handle (subtask).
"""

from __future__ import annotations

import mujoco
import numpy as np

from vrdagger.sim.tasks.base import StateView, Task, yaw_quat

N_DRAWERS = 3
DRAWER_HEIGHTS = (0.50, 0.70, 0.90)
HANDLE_STANDOFF = 0.06  # handle axis in front of the drawer front (local +x)
OPEN_GOAL = 0.15
NOMINAL_CABINET = np.array([0.62, 0.0, 0.0])
NOMINAL_YAW = np.pi  # local +x towards the operator (world -x)


class DrawerTask(Task):
    name = "drawer"
    mjcf = "drawer.xml"
    n_params = 1  # target drawer index
    subtask_name = "handle_contact"
    description = "Pull open the marked drawer of a three-drawer cabinet"
    start_pos = (0.15, 0.0, 0.75)
    start_quat = (1.0, 0.0, 0.0, 0.0)
    workspace_lo = (-0.3, -0.6, 0.35)
    workspace_hi = (0.62, 0.6, 1.3)
    placement = {"default": (0.03, 0.05, 0.10), "hard": (0.06, 0.15, 0.30)}

    def contact_sensors(self):
        return [(f"hand_handle{i}", mujoco.mjtObj.mjOBJ_GEOM, f"drawer{i}_handle") for i in range(N_DRAWERS)]

    def bind(self, model: mujoco.MjModel) -> None:
        self.slide_qpos = np.array([int(model.joint(f"drawer{i}_slide").qposadr[0]) for i in range(N_DRAWERS)])
        self.slide_dof = np.array([int(model.joint(f"drawer{i}_slide").dofadr[0]) for i in range(N_DRAWERS)])
        self.cabinet_mocap = int(model.body("cabinet").mocapid[0])
        self.marker_mocap = int(model.body("target_marker").mocapid[0])
        self.contact_adr = np.array([int(model.sensor(f"hand_handle{i}").adr[0]) for i in range(N_DRAWERS)])
        self._bound = True

    def sample(self, rng, difficulty, model, data) -> np.ndarray:
        dx, dy, dyaw = self.placement[difficulty]
        pos = NOMINAL_CABINET + rng.uniform(-1, 1, 3) * np.array([dx, dy, 0.0])
        yaw = NOMINAL_YAW + rng.uniform(-dyaw, dyaw)
        data.mocap_pos[self.cabinet_mocap] = pos
        data.mocap_quat[self.cabinet_mocap] = yaw_quat(yaw)
        target = int(rng.integers(N_DRAWERS))
        c, s = np.cos(yaw), np.sin(yaw)
        # the marker sits beside the target drawer's front, on the cabinet's left (local +y) edge
        local = np.array([0.02, 0.23, DRAWER_HEIGHTS[target] + 0.05])
        data.mocap_pos[self.marker_mocap] = pos + np.array(
            [c * local[0] - s * local[1], s * local[0] + c * local[1], local[2]]
        )
        return np.array([float(target)])

    @property
    def privileged_layout(self) -> dict[str, int]:
        return {
            "openings": N_DRAWERS,
            "velocities": N_DRAWERS,
            "target": N_DRAWERS,
            "cabinet_pos": 3,
            "cabinet_quat": 4,
        }

    def _target(self, s: StateView) -> np.ndarray:
        return s.params(1)[:, 0].astype(int)

    def privileged(self, s: StateView) -> np.ndarray:
        onehot = np.eye(N_DRAWERS)[np.clip(self._target(s), 0, N_DRAWERS - 1)]
        return np.concatenate(
            [
                s.qpos[:, self.slide_qpos],
                s.qvel[:, self.slide_dof],
                onehot,
                s.mocap_pos[:, self.cabinet_mocap],
                s.mocap_quat[:, self.cabinet_mocap],
            ],
            axis=1,
        )

    def opening(self, s: StateView) -> np.ndarray:
        return np.take_along_axis(s.qpos[:, self.slide_qpos], self._target(s)[:, None], axis=1)[:, 0]

    def success(self, s: StateView) -> np.ndarray:
        return self.opening(s) >= OPEN_GOAL

    def approach_body(self, s: StateView) -> str:
        return f"drawer{int(self._target(s)[0])}"

    def progress(self, s: StateView) -> np.ndarray:
        return np.clip(self.opening(s) / OPEN_GOAL, 0.0, 1.0)

    def subtask(self, s: StateView) -> np.ndarray:
        found = s.sensordata[:, self.contact_adr]
        return np.take_along_axis(found, self._target(s)[:, None], axis=1)[:, 0] > 0.5
