"""Drawer expert: hook the fingers over and behind the target handle, then pull along the slide axis.

Cabinet frame C (yaw only): x_C out of the front. Grasp frame: fingers into the cabinet (x_h = -x_C), back of
the hand up (z_h = +z), so the handle bar runs across the fingers. With the handle centre h (world, at the
current opening) the grasp wrist pose is  p_g = h - R_h b,  b = (0.112, -0.005, -0.024) the bar's place in the
hand frame (under the proximal phalanges, fingertips beyond it). Phases, re-decided from the state each step:
    approach  p_g + 0.10 x_C + 0.07 z        (in front of and above the handle, fingers pre-curled)
    align     p_g + 0.07 z                   (above the handle, fingertips over the gap behind the bar)
    descend   p_g                            (fingertips drop behind the bar)
    close     hook posture, hold             (fingers curl under the bar)
    pull      p_g + lead x_C                 (p_g follows the handle as the drawer opens)
    release   open the fingers and back off once the drawer is open
The gripper instead comes straight in front of the bar and pinches it (jaws opening vertically).
If the hand drifts more than 3.5 cm from p_g while hooked, it lifts, re-opens and approaches again.
Taking over mid-episode (a correction), it carries on from the phase the hand is in (`takeover_phase`), as a
person would, rather than backing off to the approach pose: hooked at p_g pull, at p_g close, over or behind the
bar descend, above it in front align (`taking_over`; a demonstration starts with the approach).
"""

from __future__ import annotations

import numpy as np

from vrdagger.geometry.rotations import quat_to_mat
from vrdagger.operators.experts.base import Expert, frame_from_axes, pose_error
from vrdagger.operators.experts.postures import posture
from vrdagger.sim.tasks.drawer import DRAWER_HEIGHTS, HANDLE_STANDOFF, OPEN_GOAL

PRE_HOOK = {"xhand_right": [0.0, -0.3, 0.0, 0.0, 0.2, 1.2, 0.2, 1.2, 0.2, 1.2, 0.2, 1.2]}


class DrawerExpert(Expert):
    task_name = "drawer"

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        j = self.jitter
        self.bar_in_hand = np.array([0.112 + 0.004 * j[0], -0.005 + 0.006 * j[1], -0.024])
        self.lead = 0.06 + 0.01 * j[2]
        self.close_steps = int(round(6 + 2 * j[3]))
        self.lift = 0.07 + 0.01 * j[4]

    def _posture(self, name: str) -> np.ndarray:
        if name == "pre_hook" and self.embodiment in PRE_HOOK:
            return np.array(PRE_HOOK[self.embodiment])
        return posture(self.embodiment, "hook_open" if name == "pre_hook" else name)

    def _grasp(self, obs) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
        """(cabinet rotation R_C, the target drawer's opening, grasp wrist position p_g, grasp rotation)."""
        f = self.task.unpack(obs["privileged"])
        k = int(np.argmax(f["target"]))
        rc = quat_to_mat(f["cabinet_quat"])
        xc = rc[:, 0]
        opening = float(f["openings"][k])
        handle = f["cabinet_pos"] + rc @ np.array([opening + HANDLE_STANDOFF, 0.0, DRAWER_HEIGHTS[k]])
        if self.embodiment == "parallel_gripper":  # jaws into the cabinet, opening vertically: pinch the bar
            rot = frame_from_axes(-xc, np.cross(-xc, np.array([0.0, 0.0, 1.0])))
            return rc, opening, handle - rot @ np.array([0.1, 0.0, 0.0]), rot
        rot = frame_from_axes(-xc, np.array([0.0, 0.0, 1.0]))
        return rc, opening, handle - rot @ self.bar_in_hand, rot

    def takeover_phase(self, obs, ee_pos, ee_rot) -> str:
        """By the wrist's offset from the grasp pose p_g: the phase whose target the hand can go straight to
        without its fingers crossing the bar."""
        rc, _, p_g, _ = self._grasp(obs)
        offset = ee_pos - p_g
        out, side, up = rc.T @ offset  # along x_C (out of the cabinet), sideways, up
        if self.holds(obs["hand_qpos"], "hook") and np.linalg.norm(offset) < 0.035:  # a hook's tolerance (`plan`)
            return "pull"
        if np.linalg.norm(offset) < 0.02:
            return "close"
        if self.embodiment == "parallel_gripper" or abs(side) > 0.03:
            return "approach"
        if -0.08 <= out <= 0.02 and 0.0 <= up <= self.lift + 0.03:
            return "descend"  # fingertips over the gap behind the bar
        if 0.02 < out <= 0.15 and 0.03 <= up <= self.lift + 0.05:
            return "align"  # in front of the bar and above it
        return "approach"

    def plan(self, obs, ee_pos, ee_rot):
        rc, opening, p_g, rot = self._grasp(obs)
        xc = rc[:, 0]
        up = np.array([0.0, 0.0, 1.0])
        err = float(np.linalg.norm(ee_pos - p_g))
        if opening >= OPEN_GOAL + 0.03 or self.phase == "release":
            self.set_phase("release")
            q = self._posture("hook_open")
            target = p_g + 0.08 * xc + 0.04 * up if self.phase_steps > 4 else ee_pos
            return target, rot, q
        if self.phase in ("close", "pull") and err > 0.035:
            self.set_phase("approach")
        if self.phase == "approach" and self.embodiment == "parallel_gripper":
            target = p_g + 0.08 * xc  # straight in front of the bar, then in
            ep, er = pose_error(ee_pos, ee_rot, target, rot)
            if ep < 0.015 and er < 0.12:
                self.set_phase("descend")
            return target, rot, self._posture("hook_open")
        if self.phase == "approach":
            target = p_g + 0.10 * xc + self.lift * up
            ep, er = pose_error(ee_pos, ee_rot, target, rot)
            if ep < 0.03 and er < 0.2:
                self.set_phase("align")
            return target, rot, self._posture("pre_hook")
        if self.phase == "align":
            target = p_g + self.lift * up
            ep, er = pose_error(ee_pos, ee_rot, target, rot)
            if ep < 0.012 and er < 0.12:
                self.set_phase("descend")
            return target, rot, self._posture("pre_hook")
        if self.phase == "descend":
            if err < 0.01:
                self.set_phase("close")
            return p_g, rot, self._posture("pre_hook")
        if self.phase == "close":
            if self.phase_steps >= self.close_steps:
                self.set_phase("pull")
            return p_g, rot, self._posture("hook")
        # pull
        return p_g + self.lead * xc, rot, self._posture("hook")
