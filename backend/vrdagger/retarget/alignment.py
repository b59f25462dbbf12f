"""Alignment monitor (paper, Sec. Teleoperation): mean keypoint error between the tracked hand and the robot hand.

    e_t = (1/K) sum_k |K^H_k - X^R_k|       (world frame; K^H calibrated human keypoints, X^R the simulated
                                            robot's keypoint sites, over the embodiment's correspondences)

The state is green (ok) while e_t <= tau and red above; recording pauses while red (tau = 0.15 m in all the
paper's experiments). An optional hysteresis h makes red -> green need e_t <= tau - h. Lost tracking is red.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class AlignmentState:
    error: float  # metres (nan when tracking is lost)
    ok: bool
    changed: bool


class AlignmentMonitor:
    def __init__(self, tau: float = 0.15, hysteresis: float = 0.0):
        if tau <= 0 or hysteresis < 0 or hysteresis >= tau:
            raise ValueError(f"need tau > 0 and 0 <= hysteresis < tau, got tau={tau}, hysteresis={hysteresis}")
        self.tau, self.hysteresis = float(tau), float(hysteresis)
        self.ok = False
        self.error = float("nan")
        self.red_frames = 0
        self.green_frames = 0

    @staticmethod
    def mean_error(human: np.ndarray, robot: np.ndarray) -> float:
        return float(np.linalg.norm(human - robot, axis=1).mean())

    def matches(self, human: np.ndarray, robot: np.ndarray) -> bool:
        """Whether these keypoints would turn the state green from red (tau - hysteresis); the state is unchanged."""
        return self.mean_error(human, robot) <= self.tau - self.hysteresis

    def update(self, human: np.ndarray | None, robot: np.ndarray) -> AlignmentState:
        """human (K, 3) calibrated keypoints or None when tracking is lost; robot (K, 3) in the same order."""
        was = self.ok
        if human is None:
            self.error, self.ok = float("nan"), False
        else:
            self.error = self.mean_error(human, robot)
            limit = self.tau - (self.hysteresis if not was else 0.0)
            self.ok = self.error <= limit
        if self.ok:
            self.green_frames += 1
        else:
            self.red_frames += 1
        return AlignmentState(self.error, self.ok, self.ok != was)
