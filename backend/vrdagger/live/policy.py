"""The policy that drives an intervention session: observation -> delta-mode action, and `reset` at each new
episode (a chunking policy forgets its observation history and the actions it has queued).

`vrdagger.policy.live_policy.LivePolicy` is one (the live package does not import the policy package: the hub and
the worker load it); without one the robot holds (`HoldingPolicy`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class Policy(Protocol):
    def __call__(self, obs: dict) -> np.ndarray: ...
    def reset(self) -> None: ...


class HoldingPolicy:
    """No trained policy: the robot holds its joint targets and its wrist where it is."""

    def __init__(self, env):
        self.env = env

    def __call__(self, obs: dict) -> np.ndarray:
        return self.env.hold_action()

    def reset(self) -> None:
        pass
