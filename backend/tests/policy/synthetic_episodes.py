"""Synthetic episodes for the policy tests: a point that reaches a goal in the plane."""

from __future__ import annotations

import numpy as np


def reach_episodes(
    n: int, length: int = 24, seed: int = 0, images: bool = False, goal_range: float = 1.0
) -> list[dict[str, np.ndarray]]:
    """A point in the plane moves to a goal: proprio = position, object = goal, action = clipped step."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        goal = rng.uniform(-goal_range, goal_range, 2)
        p = rng.uniform(-1, 1, 2)
        ps, acts = [], []
        for _ in range(length):
            a = np.clip(goal - p, -0.15, 0.15)
            ps.append(p.copy())
            acts.append(a)
            p = p + a
        ep: dict[str, np.ndarray] = {
            "proprio": np.array(ps, np.float32),
            "object": np.tile(goal, (length, 1)).astype(np.float32),
            "action": np.array(acts, np.float32),
        }
        if images:
            ep["image.front"] = rng.integers(0, 255, (length, 24, 24, 3), dtype=np.uint8)
        out.append(ep)
    return out
