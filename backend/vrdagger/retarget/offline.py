"""Offline retargeting of stored human keypoints to any embodiment (the dataset job's retargeter).

`retargeter_for(embodiment_id)` gives `retarget(keypoints (T, 25, 7)) -> joint targets (T, n_joints)`: the
live retargeter run over the episode in order, warm-started frame to frame exactly as during teleoperation,
with frames whose keypoints are all zero treated as lost tracking (the last solution is held).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from vrdagger.retarget.retargeter import Retargeter


def retargeter_for(embodiment_id: str, control_hz: float = 30.0) -> Callable[[np.ndarray], np.ndarray]:
    def retarget(keypoints: np.ndarray) -> np.ndarray:
        solver = Retargeter(embodiment_id)  # fresh warm start per episode
        keypoints = np.asarray(keypoints, dtype=np.float64)
        targets = np.empty((len(keypoints), solver.n))
        for index, frame in enumerate(keypoints):
            positions = frame[:, :3]
            tracked = bool(np.isfinite(positions).all() and np.abs(positions).sum() > 0)
            result = solver.solve(positions if tracked else np.zeros((25, 3)), index / control_hz, tracked)
            targets[index] = result.q
        return targets

    return retarget
