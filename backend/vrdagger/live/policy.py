"""The policy that drives an intervention session: observation -> delta-mode action, and `reset` at each new
episode (a chunking policy forgets its observation history and the actions it has queued).

`vrdagger.policy.live_policy.LivePolicy` is one; a plain function becomes one through `StatelessPolicy`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np


class Policy(Protocol):
    def __call__(self, obs: dict) -> np.ndarray: ...
    def reset(self) -> None: ...


class StatelessPolicy:
    """A plain observation -> action function as a `Policy` (it has nothing to forget)."""

    def __init__(self, act: Callable[[dict], np.ndarray]):
        self.act = act

    def __call__(self, obs: dict) -> np.ndarray:
        return self.act(obs)

    def reset(self) -> None:
        pass


class HoldingPolicy:
    """No trained policy: the robot holds its joint targets and its wrist where it is."""

    def __init__(self, env):
        self.env = env

    def __call__(self, obs: dict) -> np.ndarray:
        return self.env.hold_action()

    def reset(self) -> None:
        pass
