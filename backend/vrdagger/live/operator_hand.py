"""The operator's driving hand, tick by tick: the applied hand frame's hand on `side` if it is usable (tracked
and plausible, `HandInput`), scaled by the operator's calibration.

CALIBRATE (`start_calibration`) measures the scale from the next `calibration_frames` tracked frames of an open,
flat hand; the frames read meanwhile still use the previous scale, and the retargeter restarts from a rigid fit
once the new one applies (the hand's size just changed under it).
"""

from __future__ import annotations

import numpy as np

from vrdagger.protocol import frames
from vrdagger.retarget.calibration import HandCalibration, calibrate
from vrdagger.retarget.hand_input import HandInput
from vrdagger.retarget.retargeter import Retargeter


class OperatorHand:
    def __init__(self, side: str, retargeter: Retargeter, scale: float | None = None, calibration_frames: int = 15):
        self.side = side
        self.retargeter = retargeter
        self.calibration = HandCalibration(scale=scale or 1.0)
        self.calibration_frames = calibration_frames
        self._calibrating: list[np.ndarray] | None = None

    def start_calibration(self) -> None:
        self._calibrating = []

    def read(self, hand_frame: frames.HandFrame | None) -> np.ndarray | None:
        """(25, 3) calibrated world positions of the driving hand, or None while tracking is lost."""
        if hand_frame is None:
            return None
        hand = HandInput.from_frame(hand_frame, self.side)
        if not hand.tracked:
            return None
        human = self.calibration.apply(hand.positions)
        if self._calibrating is not None:
            self._calibrating.append(hand.positions.copy())
            if len(self._calibrating) >= self.calibration_frames:
                self.calibration = calibrate(self._calibrating, self.retargeter)
                self._calibrating = None
                self.retargeter.reset()
        return human

    def keypoints(self, hand_frame: frames.HandFrame | None) -> np.ndarray | None:
        """The frame's raw (25, 7) joints of the driving hand, as recorded with each human step."""
        if hand_frame is None:
            return None
        return hand_frame.right if self.side == "right" else hand_frame.left
