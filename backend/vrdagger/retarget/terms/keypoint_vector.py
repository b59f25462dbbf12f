"""Finger configuration term: weighted keypoint vectors, the first sum of Eq. 1.

For N vectors i, each from an origin keypoint a_i to a target keypoint b_i (on both hands),

    v^H_i = K^H_{b_i} - K^H_{a_i}                       (human, world frame)
    v^R_i(q) = K^R_{b_i}(q) - K^R_{a_i}(q)              (robot, wrist frame)
    r_i = sqrt(w_i) (R v^R_i(q) - v^H_i)                cost  sum_i w_i |v^H_i - R v^R_i(q)|^2

Jacobian (columns dq | dt | dw):

    d r_i / d q  = sqrt(w_i) R (J_{b_i} - J_{a_i})
    d r_i / d t  = 0                                    (vectors are translation invariant)
    d r_i / d w  = -sqrt(w_i) R [v^R_i]x                (from R exp([dw]x) v ~= R v + R (dw x v))

The differences are one matmul with the (N, S) incidence matrix D (D[i, b_i] = 1, D[i, a_i] = -1).
"""

from __future__ import annotations

import numpy as np

from vrdagger.geometry.lie import hat
from vrdagger.retarget.terms.base import Evaluation, FrameTarget, Term


class KeypointVectorTerm(Term):
    def __init__(
        self,
        robot_origin: np.ndarray,
        robot_target: np.ndarray,
        human_origin: np.ndarray,
        human_target: np.ndarray,
        weights: np.ndarray,
        n_joints: int,
        n_sites: int,
    ):
        """Indices into the robot keypoint sites (robot_*) and into the 25 WebXR joints (human_*)."""
        self.ro, self.rt = np.asarray(robot_origin), np.asarray(robot_target)
        self.ho, self.ht = np.asarray(human_origin), np.asarray(human_target)
        self.weights = np.asarray(weights, dtype=float)
        self.sqrt_w = np.sqrt(self.weights)[:, None]
        k = len(self.weights)
        self.dim = 3 * k
        self.n = n_joints
        self.incidence = np.zeros((k, n_sites))
        self.incidence[np.arange(k), self.rt] += 1.0
        self.incidence[np.arange(k), self.ro] -= 1.0
        self.weighted_incidence = self.incidence * self.sqrt_w

    def human_vectors(self, human: np.ndarray) -> np.ndarray:
        return human[self.ht] - human[self.ho]

    def set_target(self, target: FrameTarget) -> None:
        self.target = target
        self._goal = self.human_vectors(target.human) * self.sqrt_w

    def compute_residual(self, ev: Evaluation) -> np.ndarray:
        return ((self.weighted_incidence @ ev.sites) @ ev.rot.T - self._goal).reshape(-1)

    def compute_jacobian(self, ev: Evaluation) -> np.ndarray:
        k, n = len(self.weights), self.n
        out = np.empty((k, 3, n + 6))
        dj = (self.weighted_incidence @ ev.jac.reshape(len(ev.sites), -1)).reshape(k, 3, n)
        out[:, :, :n] = ev.rot @ dj
        out[:, :, n : n + 3] = 0.0
        out[:, :, n + 3 :] = -ev.rot @ hat(self.weighted_incidence @ ev.sites)
        return out.reshape(self.dim, n + 6)
