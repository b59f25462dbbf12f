"""The rigid transform that best aligns two point sets (Kabsch): the retargeter's first-frame wrist guess."""

from __future__ import annotations

import numpy as np


def kabsch(source: np.ndarray, target: np.ndarray, weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rigid (R, t) minimising sum_k w_k |R source_k + t - target_k|^2 (points (K, 3))."""
    w = np.ones(len(source)) if weights is None else np.asarray(weights, float)
    w = w / w.sum()
    cs, ct = w @ source, w @ target
    h = ((source - cs) * w[:, None]).T @ (target - ct)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return r, ct - r @ cs
