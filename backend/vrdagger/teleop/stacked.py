"""Eq. 1 stacked into one least-squares problem, evaluated into preallocated buffers (the solver's fast path).

The terms (`vrdagger.teleop.terms`) define the objective, one residual each; this module evaluates the same
residuals and Jacobians with a handful of array operations per call and no allocation, which is what makes a
frame cost a fraction of a millisecond (at this size numpy's per-call overhead, not arithmetic, dominates).
A test checks that cost, J^T J and J^T r equal the terms' at random points.

Point rows. The keypoint vectors and the anchors are both linear combinations of robot keypoints: with the
robot keypoints S (K, 3) in the wrist frame, stack the weighted incidence rows of the vector term and the
sqrt(lambda_a)-scaled selection rows of the anchor term into C (L, K), and the same rows on the 25 human joints
into C_H (L, 25). With c (L,) the anchor scale (0 on vector rows) and G = C_H K^H the human side,

    vector row i:  sqrt(w_i) (R v^R_i - v^H_i)           anchor row j:  sqrt(la) (R K^R_j + t - K^H_j)

are both  R (C S)_i + c_i t - G_i.  Rotating each 3-vector by R^T (norms unchanged, so the cost, J^T J and
J^T r are unchanged) gives the wrist-frame residual

    r_i = (C S)_i - U_i,   U_i = R^T (G_i - c_i t),
    d r_i / d q = (C dS/dq)_i,   d r_i / d t = c_i R^T,   d r_i / d w = -[U_i]x

(t <- t + dt in the world frame, R <- R exp([dw]x)). The dq block needs no rotation at all.

Smoothness rows: sqrt(lambda_q) (q - q_prev) (constant Jacobian), and the pose term sqrt(lambda_T) S xi,
xi = log(T_prev^-1 T), with the Jacobian of `PoseSmoothnessTerm`.
"""

from __future__ import annotations

import numpy as np

from vrdagger.teleop import lie
from vrdagger.teleop.kinematics import HandKinematics
from vrdagger.teleop.terms import AnchorTerm, JointSmoothnessTerm, KeypointVectorTerm, PoseSmoothnessTerm
from vrdagger.teleop.terms.base import HAT_MAP

N_HUMAN = 25


class StackedProblem:
    """Residual and Jacobian of Eq. 1 at (q, R, t) for one frame, in reusable buffers.

    Call `set_frame` once per hand frame, then `residual` (runs the kinematics) and, for the point the residual
    was last evaluated at, `jacobian`. Residual buffers alternate between two slots so that a candidate can be
    evaluated without losing the current point's residual (`accept` swaps them).
    """

    def __init__(self, kin: HandKinematics, vectors: KeypointVectorTerm, anchors: AnchorTerm,
                 joint: JointSmoothnessTerm, pose: PoseSmoothnessTerm):
        self.kin = kin
        n = self.n = kin.n
        k = len(kin.site_ids)
        n_vec, n_anc = len(vectors.weights), len(anchors.rs)
        self.n_points = n_points = n_vec + n_anc
        c_robot = np.zeros((n_points, k))
        c_human = np.zeros((n_points, N_HUMAN))
        c_robot[:n_vec] = vectors.weighted_incidence
        rows = np.arange(n_vec)
        np.add.at(c_human, (rows, vectors.ht), vectors.sqrt_w[:, 0])
        np.add.at(c_human, (rows, vectors.ho), -vectors.sqrt_w[:, 0])
        for j, (site, human) in enumerate(zip(anchors.rs, anchors.hj, strict=True)):
            c_robot[n_vec + j, site] = anchors.sqrt_w
            c_human[n_vec + j, human] = anchors.sqrt_w
        self.c_robot, self.c_human = c_robot, c_human
        self.c_t = np.zeros(n_points)
        self.c_t[n_vec:] = anchors.sqrt_w
        self.c_t3 = self.c_t[:, None, None]
        self.sqrt_lq = joint.sqrt_w
        self.pose_scale = pose.scale  # sqrt(lambda_T) diag(s_t, s_r)
        self.dim = dim = n + 6
        m = self.m = 3 * n_points + n + 6
        self._r = [np.zeros(m), np.zeros(m)]  # residual slots: current point, candidate
        self._u = [np.zeros((n_points, 3)), np.zeros((n_points, 3))]  # U_i = R^T (G_i - c_i t)
        self._xi = [np.zeros(6), np.zeros(6)]
        self.slot = 0
        self.jac = np.zeros((m, dim))
        self._jac_points = self.jac[:3 * n_points].reshape(n_points, 3, dim)
        self.jac[3 * n_points:3 * n_points + n, :n] = self.sqrt_lq * np.eye(n)
        self._cj = np.zeros((n_points, 3 * n))
        self._p = np.zeros((n_points, 3))
        self._ct = np.zeros((n_points, 3))
        self._hat = np.zeros((n_points, 9))
        self.neg_hat_map = -HAT_MAP
        self.goal = np.zeros((n_points, 3))
        self.hess = np.zeros((dim, dim))
        self.grad = np.zeros(dim)
        self.q_prev = np.zeros(n)
        self.rot_prev = np.eye(3)
        self.trans_prev = np.zeros(3)

    # ---- per frame -------------------------------------------------------------------------------------------
    def set_frame(self, human: np.ndarray, q_prev: np.ndarray, rot_prev: np.ndarray, trans_prev: np.ndarray) -> None:
        """human (25, 3) calibrated keypoints, world frame; the previous solution for the smoothness terms."""
        np.matmul(self.c_human, human, out=self.goal)
        self.q_prev[:] = q_prev
        self.rot_prev[:] = rot_prev
        self.trans_prev[:] = trans_prev

    # ---- evaluation ------------------------------------------------------------------------------------------
    def residual(self, q: np.ndarray, rot: np.ndarray, trans: np.ndarray, slot: int) -> float:
        """Fill residual slot `slot` at (q, R, t) and return the cost |r|^2 (runs the forward kinematics)."""
        n, npt = self.n, self.n_points
        r, u = self._r[slot], self._u[slot]
        sites = self.kin.forward(q)
        np.matmul(self.c_robot, sites, out=self._p)
        np.multiply(self.c_t[:, None], trans, out=self._ct)
        np.subtract(self.goal, self._ct, out=self._ct)
        np.matmul(self._ct, rot, out=u)  # rows R^T (G_i - c_i t)
        points = r[:3 * npt].reshape(npt, 3)
        np.subtract(self._p, u, out=points)
        joint = r[3 * npt:3 * npt + n]
        np.subtract(q, self.q_prev, out=joint)
        joint *= self.sqrt_lq
        rp = self.rot_prev
        xi = self._xi[slot]
        xi[:] = lie.se3_log(rp.T @ rot, rp.T @ (trans - self.trans_prev))
        np.multiply(self.pose_scale, xi, out=r[3 * npt + n:])
        return float(r @ r)

    def jacobian(self, rot: np.ndarray, slot: int) -> None:
        """J at the point whose residual fills `slot`, which must be the last one evaluated (the kinematics
        data still hold it); then J^T J and J^T r into `hess` / `grad`."""
        n, npt = self.n, self.n_points
        site_jac = self.kin.jacobians()  # (K, 3, n)
        np.matmul(self.c_robot, site_jac.reshape(len(site_jac), 3 * n), out=self._cj)
        jp = self._jac_points
        jp[:, :, :n] = self._cj.reshape(npt, 3, n)
        np.multiply(self.c_t3, rot.T, out=jp[:, :, n:n + 3])
        np.matmul(self._u[slot], self.neg_hat_map, out=self._hat)  # -[U_i]x
        jp[:, :, n + 3:] = self._hat.reshape(npt, 3, 3)
        jinv = lie.se3_right_jacobian_inverse_series(self._xi[slot])
        pose = self.jac[3 * npt + n:]
        np.matmul(jinv[:, :3], rot.T, out=pose[:, n:n + 3])
        pose[:, n + 3:] = jinv[:, 3:]
        pose[:, n:] *= self.pose_scale[:, None]
        np.matmul(self.jac.T, self.jac, out=self.hess)
        np.matmul(self.jac.T, self._r[slot], out=self.grad)

    def residual_vector(self, slot: int) -> np.ndarray:
        return self._r[slot]
