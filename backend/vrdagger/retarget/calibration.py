"""Per-operator hand-size calibration: one scale factor s that maps the operator's hand onto the robot's.

The operator holds a flat open hand for a moment. From those frames we measure the human reference length

    L_H = mean over fingers f of |K^H_tip(f) - K^H_wrist|        (fingers the embodiment maps)

and compare it with the robot's L_R at its open (all-zero-flexion, clipped to limits) pose. Every later frame is
scaled about the wrist, K^H' = K^H_wrist + s (K^H - K^H_wrist), s = L_R / L_H, before retargeting and before the
alignment monitor compares hands. s is clamped to [0.5, 2] so a bad calibration cannot make the hand unusable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vrdagger.retarget.hand_input import WRIST


@dataclass
class HandCalibration:
    scale: float = 1.0
    human_length: float | None = None
    robot_length: float | None = None
    samples: int = 0

    def apply(self, positions: np.ndarray) -> np.ndarray:
        if self.scale == 1.0:
            return positions
        wrist = positions[WRIST]
        return wrist + self.scale * (positions - wrist)

    def to_dict(self) -> dict:
        return {
            "scale": self.scale,
            "human_length": self.human_length,
            "robot_length": self.robot_length,
            "samples": self.samples,
        }


def robot_reference_length(retargeter) -> float:
    """Mean wrist -> fingertip distance of the robot at its open pose (zero flexion, clipped to limits)."""
    q = np.clip(np.zeros(retargeter.n), retargeter.lower, retargeter.upper)
    sites = retargeter.kin.evaluate(q, jacobian=False).sites
    names = retargeter.keypoint_names
    wrist = sites[names.index("wrist")] if "wrist" in names else sites[0]
    tips = retargeter.fingertip_sites
    return float(np.linalg.norm(sites[tips] - wrist, axis=1).mean())


def calibrate(frames: list[np.ndarray], retargeter, bounds: tuple[float, float] = (0.5, 2.0)) -> HandCalibration:
    """Calibration from open-hand frames (each (25, 3) world positions) for this retargeter's embodiment."""
    if not frames:
        raise ValueError("calibration needs at least one tracked open-hand frame")
    joints = retargeter.fingertip_joints
    lengths = [float(np.linalg.norm(f[joints] - f[WRIST], axis=1).mean()) for f in frames]
    human = float(np.median(lengths))
    if not np.isfinite(human) or human < 1e-3:
        raise ValueError(f"calibration frames give a hand length of {human:.4f} m")
    robot = robot_reference_length(retargeter)
    scale = float(np.clip(robot / human, *bounds))
    return HandCalibration(scale, human, robot, len(frames))
