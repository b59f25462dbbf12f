"""Pan: grasp a pan by its handle from a cluttered table and place it on the target burner.

Initial state: pan centre +-3 cm and yaw +-0.3 rad about its nominal pose (default), +-7 cm and +-0.7 rad
(hard); target burner uniform over two; three clutter obstacles (fixed, mocap) placed uniformly on the
table, rejected if they overlap the pan (with its handle), a burner or each other; the wrist starts perturbed.
Goal (task): the pan rests on the target burner: centre within 5 cm of the burner centre (xy), base within
1.5 cm of the table, tilt below 15 degrees. Subtask (grasp): the hand touches the pan with the pan lifted more
than 3 cm off the table.
"""

from __future__ import annotations

import mujoco
import numpy as np

from vrdagger.sim.tasks.base import StateView, Task, yaw_quat

TABLE_Z = 0.75
PAN_REST_Z = TABLE_Z + 0.006
BURNERS = np.array([[0.60, 0.20], [0.60, -0.15]])
NOMINAL_PAN = np.array([0.30, 0.05])
NOMINAL_YAW = -np.pi / 2  # handle towards the operator's right (world -y)
HANDLE_LOCAL = (0.125, 0.23, 0.05)  # flat handle from x=0.125 to 0.23 at height 0.05 in the pan frame
PLACE_RADIUS = 0.05
MAX_TILT = np.deg2rad(15)
CLUTTER = (("clutter0", 0.05, 0.79), ("clutter1", 0.035, 0.795), ("clutter2", 0.06, 0.775))  # name, radius, z


class PanTask(Task):
    name = "pan"
    mjcf = "pan.xml"
    n_params = 1  # target burner index
    subtask_name = "grasp"
    description = "Grasp the pan from a cluttered table and place it on the marked burner"
    start_pos = (0.12, 0.0, 0.98)
    start_quat = (1.0, 0.0, 0.0, 0.0)
    workspace_lo = (-0.2, -0.55, 0.76)
    workspace_hi = (0.85, 0.55, 1.4)
    placement = {"default": (0.03, 0.3), "hard": (0.07, 0.7)}

    def contact_sensors(self):
        return [("hand_pan", mujoco.mjtObj.mjOBJ_BODY, "pan")]

    def bind(self, model: mujoco.MjModel) -> None:
        j = model.joint("pan_free")
        self.pan_qpos, self.pan_dof = int(j.qposadr[0]), int(j.dofadr[0])
        self.clutter_mocap = np.array([int(model.body(n).mocapid[0]) for n, _, _ in CLUTTER])
        self.marker_mocap = int(model.body("target_marker").mocapid[0])
        self.contact_adr = int(model.sensor("hand_pan").adr[0])
        self._bound = True

    def sample(self, rng, difficulty, model, data) -> np.ndarray:
        dpos, dyaw = self.placement[difficulty]
        pan_xy = NOMINAL_PAN + rng.uniform(-dpos, dpos, 2)
        yaw = NOMINAL_YAW + rng.uniform(-dyaw, dyaw)
        data.qpos[self.pan_qpos : self.pan_qpos + 3] = [pan_xy[0], pan_xy[1], PAN_REST_Z]
        data.qpos[self.pan_qpos + 3 : self.pan_qpos + 7] = yaw_quat(yaw)
        target = int(rng.integers(len(BURNERS)))
        data.mocap_pos[self.marker_mocap] = [BURNERS[target, 0], BURNERS[target, 1], TABLE_Z + 0.0025]
        handle_mid = pan_xy + 0.18 * np.array([np.cos(yaw), np.sin(yaw)])
        keep_out = [(pan_xy, 0.10), (handle_mid, 0.07), *((b, 0.12) for b in BURNERS)]
        for (_, radius, z), mid in zip(CLUTTER, self.clutter_mocap, strict=True):
            xy = np.array([rng.uniform(0.12, 0.8), rng.uniform(-0.45, 0.45)])
            for _ in range(199):  # at most 200 draws; the last one stays if none is clear
                if all(np.linalg.norm(xy - c) > r + radius + 0.02 for c, r in keep_out):
                    break
                xy = np.array([rng.uniform(0.12, 0.8), rng.uniform(-0.45, 0.45)])
            keep_out.append((xy, radius))
            data.mocap_pos[mid] = [xy[0], xy[1], z]
            data.mocap_quat[mid] = yaw_quat(rng.uniform(-np.pi, np.pi))
        return np.array([float(target)])

    @property
    def privileged_layout(self) -> dict[str, int]:
        return {
            "pan_pos": 3,
            "pan_quat": 4,
            "pan_linvel": 3,
            "pan_angvel": 3,
            "target_pos": 3,
            "clutter_pos": 3 * len(CLUTTER),
        }

    def target_pos(self, s: StateView) -> np.ndarray:
        idx = np.clip(s.params(1)[:, 0].astype(int), 0, len(BURNERS) - 1)
        return np.concatenate([BURNERS[idx], np.full((len(idx), 1), PAN_REST_Z)], axis=1)

    def privileged(self, s: StateView) -> np.ndarray:
        q, v = s.qpos, s.qvel
        clutter = s.mocap_pos[:, self.clutter_mocap].reshape(len(q), -1)
        return np.concatenate(
            [
                q[:, self.pan_qpos : self.pan_qpos + 7],
                v[:, self.pan_dof : self.pan_dof + 6],
                self.target_pos(s),
                clutter,
            ],
            axis=1,
        )

    def success(self, s: StateView) -> np.ndarray:
        pos = s.qpos[:, self.pan_qpos : self.pan_qpos + 3]
        quat = s.qpos[:, self.pan_qpos + 3 : self.pan_qpos + 7]
        # tilt: angle between the pan's z axis and world z; cos = 1 - 2 (qx^2 + qy^2)
        cos_tilt = 1 - 2 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)
        near = np.linalg.norm(pos[:, :2] - self.target_pos(s)[:, :2], axis=1) < PLACE_RADIUS
        return near & (pos[:, 2] < PAN_REST_Z + 0.015) & (cos_tilt > np.cos(MAX_TILT))

    def approach_body(self, s: StateView) -> str:
        return "pan"

    def progress(self, s: StateView) -> np.ndarray:
        """Two halves, as the task reads to a person: lifting the pan (up to the subtask's 3 cm, in hand), then
        carrying it to the burner (the remaining xy distance, against the nominal start's distance); 1 placed."""
        pos = s.qpos[:, self.pan_qpos : self.pan_qpos + 3]
        held = s.sensordata[:, self.contact_adr] > 0.5
        lift = np.where(held, np.clip((pos[:, 2] - PAN_REST_Z) / 0.03, 0.0, 1.0), 0.0)
        distance = np.linalg.norm(pos[:, :2] - self.target_pos(s)[:, :2], axis=1)
        start = np.linalg.norm(BURNERS - NOMINAL_PAN, axis=1).max()
        carried = np.clip(1.0 - (distance - PLACE_RADIUS) / (start - PLACE_RADIUS), 0.0, 1.0)
        moving = lift >= 1.0
        return np.where(self.success(s), 1.0, np.where(moving, 0.5 + 0.5 * carried, 0.5 * lift))

    def subtask(self, s: StateView) -> np.ndarray:
        lifted = s.qpos[:, self.pan_qpos + 2] > PAN_REST_Z + 0.03
        return lifted & (s.sensordata[:, self.contact_adr] > 0.5)
