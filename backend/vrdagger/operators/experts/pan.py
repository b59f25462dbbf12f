"""Pan expert: wrap the fingers around the handle, lift, carry over the target burner, lower, release.

Pan frame P (origin at the base centre, handle along x_P at height 0.05). Grasp frame: back of the hand up
(z_h = +z), the handle across the fingers (y_h = -u, u the handle direction projected on the table), fingers
away from the pan's side (x_h = y_h x z_h). The handle point g = c + R_P (s_g, 0, 0.05) sits at
b = (0.074, -0.005, -0.024) in the hand frame (under the palm, behind the finger roots), so the wrist grasp pose
is p_g = g - R_h b. After closing, the expert servoes the *pan*: the wrist target is p_ee + (c* - c), c* the
pan's way-point (lift to 15 cm, carry over the burner, lower to the table), and the wrist turns by the
rotation that brings the pan's axis back to vertical (a person levels a pan that tips in the hand). Phases
are re-decided each step; a handle more than 4 cm from its place in the hand during transport means a lost
grasp: open, approach and grasp again. The gripper points its jaws down and pinches the handle across its width.
Taking over mid-episode (a correction), it carries on from the phase the hand is in (`takeover_phase`), as a
person would: holding the pan lift, carry, lower or release it by where the pan is, at the handle close, above it
descend (`taking_over`; a demonstration starts with the approach).
"""

from __future__ import annotations

import numpy as np

from vrdagger.geometry.rotations import axis_angle_to_mat, quat_to_mat
from vrdagger.operators.experts.base import Expert, frame_from_axes, pose_error
from vrdagger.operators.experts.postures import posture
from vrdagger.sim.tasks.pan import HANDLE_LOCAL, PAN_REST_Z

CARRY = 0.15


class PanExpert(Expert):
    task_name = "pan"

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        j = self.jitter
        self.s_g = 0.18 + 0.01 * j[0]
        self.bar_in_hand = np.array([0.074 + 0.002 * j[1], -0.005 + 0.005 * j[2], -0.027])
        self.carry = CARRY + 0.02 * j[3]
        self.close_steps = int(round(8 + 2 * j[4]))
        self.grasp_rot: np.ndarray | None = None

    def grasp_pose(self, f):
        rp = quat_to_mat(f["pan_quat"])
        u = rp[:, 0].copy()
        u[2] = 0.0
        u /= max(np.linalg.norm(u), 1e-9)
        y = -u
        x = np.cross(y, np.array([0.0, 0.0, 1.0]))
        rot = frame_from_axes(x, np.array([0.0, 0.0, 1.0]))
        g = f["pan_pos"] + rp @ np.array([self.s_g, 0.0, HANDLE_LOCAL[2]])
        if self.embodiment == "parallel_gripper":  # jaws down, closing across the handle's width
            rot = frame_from_axes(np.array([0.0, 0.0, -1.0]), -x)
            return g - rot @ np.array([0.1, 0.0, 0.0]), rot
        return g - rot @ self.bar_in_hand, rot

    def handle_distance(self, f, ee_pos, ee_rot) -> float:
        """Distance from where the handle should be in the hand to the handle's actual segment."""
        rp = quat_to_mat(f["pan_quat"])
        a = f["pan_pos"] + rp @ np.array([HANDLE_LOCAL[0], 0.0, HANDLE_LOCAL[2]])
        b = f["pan_pos"] + rp @ np.array([HANDLE_LOCAL[1], 0.0, HANDLE_LOCAL[2]])
        in_hand = np.array([0.1, 0.0, 0.0]) if self.embodiment == "parallel_gripper" else self.bar_in_hand
        point = ee_pos + ee_rot @ in_hand
        t = np.clip((point - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        return float(np.linalg.norm(point - (a + t * (b - a))))

    def takeover_phase(self, obs, ee_pos, ee_rot) -> str:
        """Holding the pan: lift, carry, lower or release it by where it is; else by the wrist's offset from the
        grasp pose p_g: at it close, above the handle descend."""
        f = self.task.unpack(obs["privileged"])
        p_g, _ = self.grasp_pose(f)
        if self.holds(obs["hand_qpos"], "wrap") and self.handle_distance(f, ee_pos, ee_rot) < 0.02:
            pan, target = f["pan_pos"], f["target_pos"]
            over_target = np.linalg.norm((target - pan)[:2]) < 0.015
            if over_target:  # where `plan` ends the carry, and the lowering
                return "lower" if pan[2] >= PAN_REST_Z + 0.006 else "release"
            return "carry" if pan[2] > PAN_REST_Z + self.carry - 0.03 else "lift"
        offset = ee_pos - p_g
        if np.linalg.norm(offset) < 0.02:
            return "close"
        if np.linalg.norm(offset[:2]) < 0.025 and 0.0 <= offset[2] <= 0.10:  # over the handle
            return "descend"
        return "approach"

    def plan(self, obs, ee_pos, ee_rot):
        f = self.task.unpack(obs["privileged"])
        pan, target = f["pan_pos"], f["target_pos"]
        p_g, rot = self.grasp_pose(f)
        up = np.array([0.0, 0.0, 1.0])
        held = self.phase in ("lift", "carry", "lower")
        if held and self.handle_distance(f, ee_pos, ee_rot) > 0.04:
            self.set_phase("regrasp")
        if self.phase == "regrasp":  # open and back off upwards, then approach again
            if self.phase_steps > 6:
                self.set_phase("approach")
            return ee_pos + 0.05 * up, ee_rot, posture(self.embodiment, "wrap_open")
        if self.phase == "approach":
            tgt = p_g + 0.08 * up
            ep, er = pose_error(ee_pos, ee_rot, tgt, rot)
            if ep < 0.015 and er < 0.12:
                self.set_phase("descend")
            return tgt, rot, posture(self.embodiment, "wrap_open")
        if self.phase in ("descend", "close"):
            self.noise_scale = 0.3
        if self.phase == "descend":
            if np.linalg.norm(ee_pos - p_g) < 0.008:
                self.set_phase("close")
            return p_g, rot, posture(self.embodiment, "wrap_open")
        if self.phase == "close":
            if self.phase_steps >= self.close_steps:
                self.grasp_rot = rot
                self.set_phase("lift")
            return p_g, rot, posture(self.embodiment, "wrap")
        # keep the pan level: rotate the wrist by the rotation that takes the pan's axis back to vertical
        zp = quat_to_mat(f["pan_quat"])[:, 2]
        axis = np.cross(zp, up)
        sin = float(np.linalg.norm(axis))
        hold_rot = ee_rot
        if sin > 1e-6:
            angle = float(np.arctan2(sin, zp @ up))
            hold_rot = axis_angle_to_mat(axis / sin, 0.8 * angle) @ ee_rot
        self.speed_scale = 0.6  # carry gently
        q = posture(self.embodiment, "wrap")
        if self.phase == "lift":
            want = np.array([pan[0], pan[1], PAN_REST_Z + self.carry])
            if pan[2] > PAN_REST_Z + self.carry - 0.03:
                self.set_phase("carry")
            return ee_pos + (want - pan), hold_rot, q
        if self.phase == "carry":
            want = np.array([target[0], target[1], PAN_REST_Z + self.carry])
            if np.linalg.norm((want - pan)[:2]) < 0.015:
                self.set_phase("lower")
            return ee_pos + (want - pan), hold_rot, q
        if self.phase == "lower":
            want = np.array([target[0], target[1], PAN_REST_Z + 0.002])
            if pan[2] < PAN_REST_Z + 0.006:
                self.set_phase("release")
            return ee_pos + (want - pan), hold_rot, q
        # release: open, then lift away
        tgt = ee_pos if self.phase_steps < 5 else ee_pos + 0.05 * up
        return tgt, ee_rot, posture(self.embodiment, "wrap_open")
