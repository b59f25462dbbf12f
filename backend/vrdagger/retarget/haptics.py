"""Haptics: per-fingertip contact force -> amplitude in [0, 1], for the finger colour indicators and vibration.

    x = clip((f - f_min) / (f_max - f_min), 0, 1)
    amplitude = x ** gamma                        (curve "power"; gamma < 1 makes light touches noticeable)
              = log1p(k x) / log1p(k)              (curve "log", k = `log_k`)

f is the fingertip's touch-sensor force (N), f_min a dead band against sensor noise, f_max the force that
saturates the actuator. An exponential smoother (`smoothing` in [0, 1), 0 = none) keeps motors from chattering.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CURVES = ("power", "log")


@dataclass
class HapticsConfig:
    f_min: float = 0.05
    f_max: float = 5.0
    curve: str = "power"
    gamma: float = 0.5
    log_k: float = 20.0
    smoothing: float = 0.0

    def __post_init__(self) -> None:
        if self.curve not in CURVES:
            raise ValueError(f"haptics curve must be one of {CURVES}, got {self.curve!r}")
        if not 0 <= self.f_min < self.f_max:
            raise ValueError(f"need 0 <= f_min < f_max, got {self.f_min}, {self.f_max}")
        if not 0 <= self.smoothing < 1:
            raise ValueError(f"smoothing must be in [0, 1), got {self.smoothing}")


class HapticsMapper:
    def __init__(self, n_fingers: int, config: HapticsConfig | None = None):
        self.config = config or HapticsConfig()
        self.amplitude = np.zeros(n_fingers)

    def curve(self, force: np.ndarray) -> np.ndarray:
        c = self.config
        x = np.clip((np.asarray(force, dtype=float) - c.f_min) / (c.f_max - c.f_min), 0.0, 1.0)
        if c.curve == "power":
            return x**c.gamma
        return np.log1p(c.log_k * x) / np.log1p(c.log_k)

    def update(self, force: np.ndarray) -> np.ndarray:
        target = self.curve(np.nan_to_num(np.abs(force), nan=0.0, posinf=self.config.f_max))
        a = self.config.smoothing
        self.amplitude = a * self.amplitude + (1 - a) * target
        return self.amplitude
