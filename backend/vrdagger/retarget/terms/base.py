"""What every term sees (`Evaluation`) and the interface it implements (`Term`), mink style:

term.set_target(frame)         once per hand frame: the human side (K^H, v^H) and the previous solution
term.compute_residual(ev)      r (m,) at the solver's current point
term.compute_jacobian(ev)      dr/dx (m, n + 6), columns [dq | dt | dw]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Evaluation:
    """The solver's current point: q (n,), rot (3, 3), trans (3,) (wrist pose, world), and the robot keypoints
    K^R(q) (S, 3) in the wrist frame with their joint Jacobians jac (S, 3, n)."""

    q: np.ndarray
    rot: np.ndarray
    trans: np.ndarray
    sites: np.ndarray
    jac: np.ndarray

    @property
    def n(self) -> int:
        return len(self.q)


@dataclass
class FrameTarget:
    """One frame's data: calibrated human keypoints (25, 3), world, and the previous solution."""

    human: np.ndarray
    q_prev: np.ndarray
    rot_prev: np.ndarray
    trans_prev: np.ndarray


class Term:
    """A residual r(x) whose squared norm enters the objective; J = dr/dx in the solver's tangent coordinates."""

    dim: int = 0

    def set_target(self, target: FrameTarget) -> None:
        self.target = target

    def compute_residual(self, ev: Evaluation) -> np.ndarray:
        raise NotImplementedError

    def compute_jacobian(self, ev: Evaluation) -> np.ndarray:
        raise NotImplementedError

    def cost(self, ev: Evaluation) -> float:
        r = self.compute_residual(ev)
        return float(r @ r)
