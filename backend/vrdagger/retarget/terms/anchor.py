"""Absolute pose alignment: the anchor term of Eq. 1, grounding the wrist in the shared (world) frame.

For M anchors j (robot site s_j <-> human joint h_j),

    r_j = sqrt(lambda_a) (R K^R_{s_j}(q) + t - K^H_{h_j})    cost  lambda_a sum_j |K^H_j - R K^R_j(q) - t|^2

Jacobian (columns dq | dt | dw):

    d r_j / d q = sqrt(lambda_a) R J_{s_j}
    d r_j / d t = sqrt(lambda_a) I
    d r_j / d w = -sqrt(lambda_a) R [K^R_{s_j}]x
"""

from __future__ import annotations

import numpy as np

from vrdagger.geometry.lie import hat
from vrdagger.retarget.terms.base import Evaluation, FrameTarget, Term


class AnchorTerm(Term):
    def __init__(self, robot_sites: np.ndarray, human_joints: np.ndarray, weight: float, n_joints: int):
        self.rs, self.hj = np.asarray(robot_sites), np.asarray(human_joints)
        self.weight = float(weight)
        self.sqrt_w = float(np.sqrt(weight))
        self.dim = 3 * len(self.rs)
        self.n = n_joints

    def set_target(self, target: FrameTarget) -> None:
        self.target = target
        self._goal = target.human[self.hj] * self.sqrt_w

    def world_points(self, ev: Evaluation) -> np.ndarray:
        return ev.sites[self.rs] @ ev.rot.T + ev.trans

    def compute_residual(self, ev: Evaluation) -> np.ndarray:
        return (self.world_points(ev) * self.sqrt_w - self._goal).reshape(-1)

    def compute_jacobian(self, ev: Evaluation) -> np.ndarray:
        m, n, s = len(self.rs), self.n, self.sqrt_w
        out = np.empty((m, 3, n + 6))
        out[:, :, :n] = ev.rot @ (s * ev.jac[self.rs])
        out[:, :, n : n + 3] = s * np.eye(3)
        out[:, :, n + 3 :] = -ev.rot @ hat(s * ev.sites[self.rs])
        return out.reshape(self.dim, n + 6)
