"""Human hand input in the WebXR Hand Input layout: 25 joints per hand, position + orientation, tracked flags.

`HandInput.from_frame` takes a decoded HAND_FRAME (`vrdagger.protocol.frames.HandFrame`) and keeps the hand the
embodiment is driven by. A hand is *usable* only if its bit is set and its joints are plausible: finite, within
`max_reach` of the head (when the head is tracked) or of the world origin, and no joint further than
`max_span` from the wrist. Anything else is treated as lost tracking (the actor holds the last pose and shows it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vrdagger.protocol.frames import HAND_JOINTS, HandFrame

WRIST = 0
THUMB_TIP, INDEX_TIP = HAND_JOINTS.index("thumb-tip"), HAND_JOINTS.index("index-finger-tip")


@dataclass
class HandInput:
    positions: np.ndarray  # (25, 3) float64, MuJoCo world frame
    orientations: np.ndarray  # (25, 4) quaternions (w, x, y, z)
    tracked: bool
    reason: str = ""  # why a hand flagged as tracked was not usable
    buttons: int = 0
    time: float = 0.0
    seq: int = 0

    @classmethod
    def from_frame(
        cls, frame: HandFrame, side: str = "right", max_span: float = 0.35, max_reach: float = 3.0
    ) -> HandInput:
        joints = frame.right if side == "right" else frame.left
        tracked = frame.right_tracked if side == "right" else frame.left_tracked
        pos = np.asarray(joints[:, :3], dtype=np.float64)
        quat = np.asarray(joints[:, 3:7], dtype=np.float64)
        reason = ""
        if tracked:
            reason = plausibility(pos, frame.head[:3] if frame.head_tracked else None, max_span, max_reach)
        return cls(pos, quat, tracked and not reason, reason, frame.buttons, frame.time, frame.seq)


def plausibility(pos: np.ndarray, head: np.ndarray | None, max_span: float, max_reach: float) -> str:
    """'' if the 25 joints look like a hand, else a one-line reason."""
    if not np.all(np.isfinite(pos)):
        return "non-finite joint positions"
    span = float(np.max(np.linalg.norm(pos - pos[WRIST], axis=1)))
    if span > max_span:
        return f"joints spread {span:.2f} m from the wrist (> {max_span} m)"
    origin = np.zeros(3) if head is None else np.asarray(head, dtype=np.float64)
    reach = float(np.linalg.norm(pos[WRIST] - origin))
    if reach > max_reach:
        return f"wrist {reach:.1f} m from the {'head' if head is not None else 'origin'} (> {max_reach} m)"
    return ""


def pinch_distance(pos: np.ndarray) -> float:
    """Thumb tip to index tip (m)."""
    return float(np.linalg.norm(pos[THUMB_TIP] - pos[INDEX_TIP]))
