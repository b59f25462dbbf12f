"""Joint smoothness: lambda_q |q - q_prev|^2 (Eq. 1), which also regularises joints the keypoints leave free.

r = sqrt(lambda_q) (q - q_prev),    d r / d q = sqrt(lambda_q) I,    d r / d (t, w) = 0
"""

from __future__ import annotations

import numpy as np

from vrdagger.retarget.terms.base import Evaluation, Term


class JointSmoothnessTerm(Term):
    def __init__(self, weight: float, n_joints: int):
        self.weight = float(weight)
        self.sqrt_w = float(np.sqrt(weight))
        self.dim = n_joints
        self.n = n_joints
        self._jac = np.zeros((n_joints, n_joints + 6))
        self._jac[:, :n_joints] = self.sqrt_w * np.eye(n_joints)

    def compute_residual(self, ev: Evaluation) -> np.ndarray:
        return self.sqrt_w * (ev.q - self.target.q_prev)

    def compute_jacobian(self, ev: Evaluation) -> np.ndarray:
        return self._jac
