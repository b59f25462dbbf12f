"""Eq. 1 stacked into one least-squares problem, evaluated into preallocated buffers (the solver's fast path).

The terms (`vrdagger.retarget.terms`) define the objective, one residual each; this module evaluates the same
residuals and Jacobians into preallocated buffers with one compiled call each (`stacked_kernels`), which is what
makes a frame cost a fraction of a millisecond (at this size numpy's per-call overhead, not arithmetic, dominated).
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

from vrdagger.retarget import stacked_kernels as kernels
from vrdagger.retarget.kinematics import HandKinematics
from vrdagger.retarget.terms import AnchorTerm, JointSmoothnessTerm, KeypointVectorTerm, PoseSmoothnessTerm

N_HUMAN = 25


class StackedProblem:
    """Residual and Jacobian of Eq. 1 at (q, R, t) for one frame, in reusable buffers.

    Call `set_frame` once per hand frame, then `residual` (runs the kinematics) and, for the point the residual
    was last evaluated at, `jacobian`. Residual buffers alternate between two slots so that a candidate can be
    evaluated without losing the current point's residual (the caller keeps the slot it accepts).
    """

    def __init__(
        self,
        kin: HandKinematics,
        vectors: KeypointVectorTerm,
        anchors: AnchorTerm,
        joint: JointSmoothnessTerm,
        pose: PoseSmoothnessTerm,
    ):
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
        self._c_index, self._c_weight = kernels.sparse_rows(c_robot)
        self.c_t = np.zeros(npt)  # c_i: sqrt(lambda_a) on anchor rows, 0 on vector rows
        self.c_t[n_vec:] = anchors.sqrt_w
        self.sqrt_la = float(anchors.sqrt_w)
        self.sqrt_lq = float(joint.sqrt_w)
        self.pose_scale = np.asarray(pose.scale, dtype=float)  # sqrt(lambda_T) diag(s_t, s_r)
        self.dim = dim = n + 6
        m = self.m = 3 * npt + n + 6
        self._r = [np.zeros(m), np.zeros(m)]  # residual slots: current point, candidate
        self._p = [np.zeros((npt, 3)), np.zeros((npt, 3))]  # P = C S at each slot's point
        self._xi = [np.zeros(6), np.zeros(6)]
        self.jac = np.zeros((m, dim))
        jp = self.jac[: 3 * npt].reshape(npt, 3, dim)
        jp[n_vec:, :, n : n + 3] = self.sqrt_la * np.eye(3)  # c_i I: constant, zero on vector rows
        self.jac[3 * npt : 3 * npt + n, :n] = self.sqrt_lq * np.eye(n)
        self.goal = np.zeros((npt, 3))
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

    # ---- evaluation (the arithmetic is compiled: `vrdagger.retarget.stacked_kernels`) ------------------------------
    def residual(self, q: np.ndarray, rot: np.ndarray, trans: np.ndarray, slot: int) -> float:
        """Fill residual slot `slot` at (q, R, t) and return the cost |r|^2 (runs the forward kinematics)."""
        return kernels.residual(
            self.kin.forward(q),
            self._c_index,
            self._c_weight,
            self.c_t,
            self.goal,
            rot,
            trans,
            q,
            self.q_prev,
            self.sqrt_lq,
            self.rot_prev,
            self.trans_prev,
            self.pose_scale,
            self._p[slot],
            self._r[slot],
            self._xi[slot],
        )

    def jacobian(self, rot: np.ndarray, slot: int) -> None:
        """J at the point whose residual fills `slot`, which must be the last one evaluated (the kinematics
        data still hold it); then J^T J and J^T r into `hess` / `grad`."""
        kernels.jacobian(
            self.kin.jacobians(),
            self._c_index,
            self._c_weight,
            rot,
            self._p[slot],
            self._xi[slot],
            self.pose_scale,
            self.n,
            self.jac,
            self._r[slot],
            self.hess,
            self.grad,
        )
