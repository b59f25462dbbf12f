"""Named hand postures per embodiment (joint targets in the embodiment's action order).

XHand order: thumb bend, thumb rota1, thumb rota2, index abduction, index flex1, index flex2, middle flex1,
middle flex2, ring flex1, ring flex2, pinky flex1, pinky flex2. Gripper: the jaw opening (m).
"""

from __future__ import annotations

import numpy as np

POSTURES: dict[str, dict[str, list[float]]] = {
    "xhand_right": {
        "open": [0.35, 0.1, 0.1, 0.0, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1],
        "push": [0.15, 0.0, 0.1, 0.0, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15],
        "hook_open": [0.0, -0.3, 0.0, 0.0, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15, 0.15],
        "hook": [0.0, -0.3, 0.0, 0.0, 1.55, 1.6, 1.55, 1.6, 1.55, 1.6, 1.55, 1.6],
        "wrap_open": [0.0, -0.3, 0.0, 0.0, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2],
        "wrap": [0.0, -0.3, 0.0, 0.0, 1.55, 1.9, 1.55, 1.9, 1.55, 1.9, 1.55, 1.9],
    },
    "parallel_gripper": {
        "open": [0.045],
        "push": [0.0],
        "hook_open": [0.045],
        "hook": [0.0],
        "wrap_open": [0.045],
        "wrap": [0.0],
    },
}


def posture(embodiment: str, name: str) -> np.ndarray:
    try:
        return np.array(POSTURES[embodiment][name], dtype=float)
    except KeyError:
        raise ValueError(f"no posture {name!r} for embodiment {embodiment!r}") from None
