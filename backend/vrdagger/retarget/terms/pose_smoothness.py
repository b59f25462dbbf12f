"""Wrist pose smoothness: lambda_T |S xi|^2 with xi = log(T_prev^-1 T) in se(3) (Eq. 1).

xi = (rho, phi) (translation part first) is scaled separately for translation and rotation,

    r = sqrt(lambda_T) S xi,    S = diag(s_t I, s_r I)   (s_t per metre, s_r per radian),

so that a centimetre and a degree are traded explicitly. With the solver's perturbation t <- t + dt,
R <- R exp([dw]x), the pose moves by the right perturbation T exp(delta) with delta = (R^T dt, dw) to first
order, and log(T_prev^-1 T exp(delta)) ~= xi + J_r(xi)^-1 delta. Hence

    d r / d t = sqrt(lambda_T) S J_r(xi)^-1[:, :3] R^T,   d r / d w = sqrt(lambda_T) S J_r(xi)^-1[:, 3:],
    d r / d q = 0.

The residual uses the exact SE(3) logarithm (`lie.se3_log`). The Jacobian uses the series
J_r(xi)^-1 = I + ad(xi)/2 + ad(xi)^2/12 + O(|xi|^4) with ad(xi) = [[phi^, rho^], [0, phi^]], exact to well below
the solver's tolerance for one frame's increment (|phi| < 0.3 rad: relative error < 1e-4; the closed form
is `lie.se3_right_jacobian_inverse`, and a test checks both against finite differences).
"""

from __future__ import annotations

import numpy as np

from vrdagger.geometry import lie
from vrdagger.retarget.terms.base import Evaluation, Term


class PoseSmoothnessTerm(Term):
    dim = 6

    def __init__(self, weight: float, translation_scale: float, rotation_scale: float, n_joints: int):
        self.weight = float(weight)
        self.scale = np.sqrt(weight) * np.array([translation_scale] * 3 + [rotation_scale] * 3)
        self.n = n_joints
        self._cache: tuple[Evaluation, np.ndarray] | None = None

    def xi(self, ev: Evaluation) -> np.ndarray:
        if self._cache is not None and self._cache[0] is ev:
            return self._cache[1]
        t = self.target
        xi = lie.se3_log(t.rot_prev.T @ ev.rot, t.rot_prev.T @ (ev.trans - t.trans_prev))
        self._cache = (ev, xi)
        return xi

    def compute_residual(self, ev: Evaluation) -> np.ndarray:
        return self.scale * self.xi(ev)

    def compute_jacobian(self, ev: Evaluation) -> np.ndarray:
        jinv = lie.se3_right_jacobian_inverse_series(self.xi(ev))
        out = np.zeros((6, self.n + 6))
        out[:, self.n : self.n + 3] = jinv[:, :3] @ ev.rot.T
        out[:, self.n + 3 :] = jinv[:, 3:]
        return self.scale[:, None] * out
