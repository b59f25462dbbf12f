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

are both  r_i = R P_i + c_i t - G_i  with  P = C S  (one matmul for all rows), and

    d r_i / d q = R (C dS/dq)_i,   d r_i / d t = c_i I,   d r_i / d w = -R [P_i]x

(t <- t + dt in the world frame, R <- R exp([dw]x)): exactly the terms' rows, stacked.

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
    evaluated without losing the current point's residual (the caller keeps the slot it accepts).
    """

    def __init__(self, kin: HandKinematics, vectors: KeypointVectorTerm, anchors: AnchorTerm,
                 joint: JointSmoothnessTerm, pose: PoseSmoothnessTerm):
        self.kin = kin
        n = self.n = kin.n
        k = len(kin.site_ids)
        n_vec, n_anc = len(vectors.weights), len(anchors.rs)
        self.n_vectors, self.n_anchors = n_vec, n_anc
        self.n_points = npt = n_vec + n_anc
        c_robot = np.zeros((npt, k))
        c_human = np.zeros((npt, N_HUMAN))
        c_robot[:n_vec] = vectors.weighted_incidence
        rows = np.arange(n_vec)
        np.add.at(c_human, (rows, vectors.ht), vectors.sqrt_w[:, 0])
        np.add.at(c_human, (rows, vectors.ho), -vectors.sqrt_w[:, 0])
        for j, (site, human) in enumerate(zip(anchors.rs, anchors.hj, strict=True)):
            c_robot[n_vec + j, site] = anchors.sqrt_w
            c_human[n_vec + j, human] = anchors.sqrt_w
        self.c_robot, self.c_human = c_robot, c_human
        self.c_t = np.zeros(npt)  # c_i: sqrt(lambda_a) on anchor rows, 0 on vector rows
        self.c_t[n_vec:] = anchors.sqrt_w
        self.sqrt_la = float(anchors.sqrt_w)
        self.sqrt_lq = float(joint.sqrt_w)
        self.pose_scale = np.asarray(pose.scale, dtype=float)  # sqrt(lambda_T) diag(s_t, s_r)
        self.dim = dim = n + 6
        m = self.m = 3 * npt + n + 6
        self._r = [np.zeros(m), np.zeros(m)]  # residual slots: current point, candidate
        self._points = [r[:3 * npt].reshape(npt, 3) for r in self._r]
        self._joint = [r[3 * npt:3 * npt + n] for r in self._r]
        self._pose = [r[3 * npt + n:] for r in self._r]
        self._p = [np.zeros((npt, 3)), np.zeros((npt, 3))]  # P = C S at each slot's point
        self._points_anchor = [pts[n_vec:] for pts in self._points]
        self._xi = [np.zeros(6), np.zeros(6)]
        self.jac = np.zeros((m, dim))
        self.jac_t = self.jac.T
        jp = self.jac[:3 * npt].reshape(npt, 3, dim)
        self._jac_q = jp[:, :, :n]
        jp[n_vec:, :, n:n + 3] = self.sqrt_la * np.eye(3)  # c_i I: constant, zero on vector rows
        self._jac_w = jp[:, :, n + 3:]
        self.jac[3 * npt:3 * npt + n, :n] = self.sqrt_lq * np.eye(n)
        self._jac_pose_t = self.jac[3 * npt + n:, n:n + 3]
        self._jac_pose_w = self.jac[3 * npt + n:, n + 3:]
        self._cj = np.zeros((npt, 3 * n))
        self._cj3 = self._cj.reshape(npt, 3, n)
        self._hat = np.zeros((npt, 9))
        self._hat3 = self._hat.reshape(npt, 3, 3)
        self._neg_hat_map = -HAT_MAP
        self._anchor_t = np.zeros(3)
        self._jinv = np.zeros((6, 6))
        self._pose_scale_t = self.pose_scale[:, None]
        self.goal = np.zeros((npt, 3))
        self._goal_anchor = self.goal[n_vec:]
        self.hess = np.zeros((dim, dim))
        self.grad = np.zeros(dim)
        self.q_prev = np.zeros(n)
        self.rot_prev = np.eye(3)
        self.rot_prev_t = self.rot_prev.T
        self.trans_prev = np.zeros(3)
        self._dt = np.zeros(3)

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
        sites = self.kin.forward(q)
        p = self._p[slot]
        np.matmul(self.c_robot, sites, out=p)
        points = self._points[slot]
        np.matmul(p, rot.T, out=points)  # rows R P_i
        np.multiply(self.sqrt_la, trans, out=self._anchor_t)
        self._points_anchor[slot] += self._anchor_t  # + c_i t
        points -= self.goal  # - G_i
        joint = self._joint[slot]
        np.subtract(q, self.q_prev, out=joint)
        joint *= self.sqrt_lq
        np.subtract(trans, self.trans_prev, out=self._dt)
        xi = self._xi[slot]
        xi[:] = lie.se3_log(self.rot_prev_t @ rot, self.rot_prev_t @ self._dt)
        np.multiply(self.pose_scale, xi, out=self._pose[slot])
        r = self._r[slot]
        return float(np.dot(r, r))

    def jacobian(self, rot: np.ndarray, slot: int) -> None:
        """J at the point whose residual fills `slot`, which must be the last one evaluated (the kinematics
        data still hold it); then J^T J and J^T r into `hess` / `grad`."""
        site_jac = self.kin.jacobians()  # (K, 3, n)
        np.matmul(self.c_robot, site_jac.reshape(len(site_jac), -1), out=self._cj)
        np.matmul(rot, self._cj3, out=self._jac_q)  # R (C dS/dq)_i
        rot_t = rot.T
        np.matmul(self._p[slot], self._neg_hat_map, out=self._hat)  # -[P_i]x
        np.matmul(rot, self._hat3, out=self._jac_w)  # -R [P_i]x
        jinv = self._right_jacobian_inverse(self._xi[slot])
        np.matmul(jinv[:, :3], rot_t, out=self._jac_pose_t)
        self._jac_pose_t *= self._pose_scale_t
        np.multiply(jinv[:, 3:], self._pose_scale_t, out=self._jac_pose_w)
        np.matmul(self.jac_t, self.jac, out=self.hess)
        np.matmul(self.jac_t, self._r[slot], out=self.grad)

    def _right_jacobian_inverse(self, xi: np.ndarray) -> np.ndarray:
        """J_r(xi)^-1 ~= I + ad/2 + ad^2/12 (`lie.se3_right_jacobian_inverse_series`), into a buffer."""
        jinv = self._jinv
        if not xi.any():  # the warm start itself: xi = log(T_prev^-1 T_prev) = 0
            jinv.fill(0.0)
            jinv.flat[::7] = 1.0
            return jinv
        x, y, z, a, b, c = xi.tolist()
        # ad(xi) = [[phi^, rho^], [0, phi^]], rho = (x, y, z), phi = (a, b, c)
        ad = np.array([[0.0, -c, b, 0.0, -z, y], [c, 0.0, -a, z, 0.0, -x], [-b, a, 0.0, -y, x, 0.0],
                       [0.0, 0.0, 0.0, 0.0, -c, b], [0.0, 0.0, 0.0, c, 0.0, -a], [0.0, 0.0, 0.0, -b, a, 0.0]])
        np.matmul(ad, ad, out=jinv)
        jinv *= 1.0 / 12.0
        ad *= 0.5
        jinv += ad
        jinv.flat[::7] += 1.0
        return jinv

    def residual_vector(self, slot: int) -> np.ndarray:
        return self._r[slot]
