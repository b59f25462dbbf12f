"""Valve expert: push a spoke around the valve axis (non-prehensile turning).

Valve frame V (the mount: origin on the wall, z out of the wall), wheel plane z = 0.09, spoke k at angle
phi_k = theta + 2 pi k / 3. A hand placement (alpha, r, h) puts the wrist at
    p = c + R_V (r rhat(alpha) + h zhat),   rhat = (cos a, sin a, 0), that = (-sin a, cos a, 0),
with the fingers pointing into the wall (x_h = -zhat), the palm facing the push direction (-z_h = that) and the
thumb outwards (y_h = rhat). Phases, re-decided from the state every step:
    approach  above the wheel, behind the chosen spoke: alpha = phi_k - delta_pre, h = h_push + clearance
    insert    straight down to h_push (fingertips past the wheel plane)
    push      alpha = phi_k - delta_contact + lead: the fingers drive the spoke counter-clockwise
    retract   after the goal rotation, lift the hand off the wheel
Losing the spoke (hand ahead of it, or lifted off) sends the expert back to approach with a newly chosen spoke.
Taking over mid-episode (a correction), it carries on from the phase the hand is in (`takeover_phase`), as a
person would: at push height just behind a spoke push it, above the wheel behind one insert (`taking_over`;
a demonstration starts with the approach).
"""

from __future__ import annotations

import numpy as np

from vrdagger.geometry.rotations import quat_to_mat
from vrdagger.operators.experts.base import Expert, frame_from_axes, pose_error, wrap
from vrdagger.operators.experts.postures import posture
from vrdagger.sim.tasks.valve import N_SPOKES, WHEEL_OFFSET

HAND_LENGTH = {"xhand_right": 0.19, "parallel_gripper": 0.12}


class ValveExpert(Expert):
    task_name = "valve"

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.spoke: int | None = None
        j = self.jitter
        self.r_h = 0.068 + 0.006 * j[0]
        self.delta_pre = 0.62 + 0.08 * j[1]
        self.delta_contact = 0.30
        self.lead = 0.30 + 0.05 * j[2]
        self.depth = 0.035 + 0.005 * j[3]
        self.clearance = 0.06 + 0.01 * j[4]

    def _frame(self, obs):
        f = self.task.unpack(obs["privileged"])
        rv = quat_to_mat(f["mount_quat"])
        center = f["mount_pos"] + rv[:, 2] * WHEEL_OFFSET
        return f, rv, center

    def placement(self, rv, center, alpha, h):
        rhat = np.array([np.cos(alpha), np.sin(alpha), 0.0])
        that = np.array([-np.sin(alpha), np.cos(alpha), 0.0])
        pos = center + rv @ (self.r_h * rhat + h * np.array([0, 0, 1.0]))
        rot = rv @ frame_from_axes(np.array([0, 0, -1.0]), -that)
        return pos, rot

    def _spokes(self, f) -> np.ndarray:
        return float(f["angle"][0]) + 2 * np.pi * np.arange(N_SPOKES) / N_SPOKES

    def _push_height(self) -> float:
        return HAND_LENGTH.get(self.embodiment, 0.19) - self.depth

    def takeover_phase(self, obs, ee_pos, ee_rot) -> str:
        """Push (the spoke kept in `self.spoke`) when at push height just behind a spoke (where pushing starts
        after an insert, or a little further on), insert when above the wheel behind one; otherwise approach,
        with the spoke chosen as at an episode's start."""
        f, rv, center = self._frame(obs)
        spokes, h_push = self._spokes(f), self._push_height()
        local = rv.T @ (ee_pos - center)
        alpha, height = float(np.arctan2(local[1], local[0])), float(local[2])
        if abs(np.hypot(local[0], local[1]) - self.r_h) > 0.03:
            return "approach"
        for k, phi in enumerate(spokes):
            ahead = float(wrap(alpha - (phi - self.delta_contact)))
            if -0.45 <= ahead <= 0.25 and abs(height - h_push) < 0.03:
                self.spoke = k
                return "push"
        for k, phi in enumerate(spokes):
            behind = abs(float(wrap(alpha - (phi - self.delta_pre))))
            if behind < 0.25 and h_push <= height <= h_push + self.clearance + 0.03:
                self.spoke = k
                return "insert"
        return "approach"

    def plan(self, obs, ee_pos, ee_rot):
        f, rv, center = self._frame(obs)
        rotation, goal = float(f["rotation"][0]), float(f["goal"][0])
        h_push = self._push_height()
        local = rv.T @ (ee_pos - center)
        alpha_hand = float(np.arctan2(local[1], local[0]))
        h_hand = float(local[2])
        spokes = self._spokes(f)
        if rotation >= goal + 0.06 or self.phase == "retract":
            self.set_phase("retract")
            pos, rot = self.placement(rv, center, alpha_hand, h_push + 0.12)
            return pos, rot, posture(self.embodiment, "push")
        if self.spoke is None:
            # the spoke needing the least wrist roll from the current orientation (y_h ~ rhat)
            yv = rv.T @ ee_rot[:, 1]
            alpha_pref = np.arctan2(yv[1], yv[0])
            self.spoke = int(np.argmin(np.abs(wrap(spokes - self.delta_pre - alpha_pref))))
            self.set_phase("approach")
        phi = spokes[self.spoke]
        if self.phase == "push":
            ahead = wrap(alpha_hand - (phi - self.delta_contact))
            if ahead > 0.25 or h_hand > h_push + 0.03:
                self.spoke = None  # lost the spoke: choose again from here
                self.set_phase("approach")
                return self.plan(obs, ee_pos, ee_rot)
            pos, rot = self.placement(rv, center, phi - self.delta_contact + self.lead, h_push)
            return pos, rot, posture(self.embodiment, "push")
        alpha_pre = phi - self.delta_pre
        if self.phase == "approach":
            far = abs(wrap(alpha_hand - alpha_pre)) > 0.25
            if far and h_hand < h_push + self.clearance - 0.03 and np.hypot(local[0], local[1]) < 0.2:
                # fingers may be in the wheel: lift first, at the current angle
                pos, rot = self.placement(rv, center, alpha_hand, h_push + self.clearance)
                return pos, rot, posture(self.embodiment, "push")
            pos, rot = self.placement(rv, center, alpha_pre, h_push + self.clearance)
            ep, er = pose_error(ee_pos, ee_rot, pos, rot)
            if ep < 0.015 and er < 0.15:
                self.set_phase("insert")
            return pos, rot, posture(self.embodiment, "push")
        # insert
        pos, rot = self.placement(rv, center, alpha_pre, h_push)
        if abs(h_hand - h_push) < 0.012:
            self.set_phase("push")
        return pos, rot, posture(self.embodiment, "push")
