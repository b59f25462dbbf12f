"""Joint wrist + finger retargeting (paper Eq. 1), solved with a bounded Levenberg-Marquardt iteration.

    min_{q, T=(R,t)}  sum_i w_i |v^H_i - R v^R_i(q)|^2                       (KeypointVectorTerm)
                    + lambda_a sum_j |K^H_j - R K^R_j(q) - t|^2              (AnchorTerm)
                    + lambda_q |q - q_prev|^2                                (JointSmoothnessTerm)
                    + lambda_T |diag(s_t, s_r) log(T_prev^-1 T)|^2           (PoseSmoothnessTerm)
    s.t.  q_l <= q <= q_u

Solver. The state is (q, t, r6): R is carried in the continuous 6D representation (its first two columns) and
mapped to SO(3) by Gram-Schmidt. Gram-Schmidt is a submersion of R^6 onto SO(3) whose differential has the
tangent space of SO(3) as its range, so a Gauss-Newton step in r6 that moves R equals a step dw in that tangent
space; the solver takes the step there (3 columns instead of 6, no null space) and retracts,
R <- GS(first two columns of R exp([dw]x)). Each iteration:

    J, r  <- stack of the terms' Jacobians and residuals (MuJoCo kinematics for K^R(q), dK^R/dq)
    dx = argmin 1/2 dx^T (J^T J + mu diag(J^T J) + eps I) dx + (J^T r)^T dx
         s.t. q_l - q <= dq <= q_u - q,  |dt_k| <= 0.25 m,  |dw_k| <= 0.5 rad      (`mujoco.mju_boxQP`)
    accept if the cost decreased (mu /= 3), else reject (mu *= 5)

with a fixed iteration budget, warm-started from the previous solution (q_{t-1}, T_{t-1}). The first frame (or
the first after tracking was lost for `reinit_after_s`) starts from the default joint pose and the rigid fit
(Kabsch) of the robot's keypoints to the human's, with a larger budget.

Correspondences come from the embodiment spec (`keypoints`, `anchors`, `fingertips`), so a hand and a
parallel gripper are retargeted by the same code: vectors from the wrist keypoint to every other keypoint
(fingertips weighted `tip_weight`, the rest `joint_weight`) and from the thumb tip to every other fingertip
(`pinch_weight`, the DexPilot pinch vectors).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from vrdagger.sim.embodiment import WEBXR_JOINTS, EmbodimentSpec, load_embodiment
from vrdagger.teleop import lie
from vrdagger.teleop.kinematics import HandKinematics
from vrdagger.teleop.terms import (
    AnchorTerm,
    Evaluation,
    FrameTarget,
    JointSmoothnessTerm,
    KeypointVectorTerm,
    PoseSmoothnessTerm,
    Term,
)

JOINT_INDEX = {name: i for i, name in enumerate(WEBXR_JOINTS)}
FINGERTIP_JOINTS = ("thumb-tip", "index-finger-tip", "middle-finger-tip", "ring-finger-tip", "pinky-finger-tip")


@dataclass
class RetargeterConfig:
    """Weights of Eq. 1 and the solver's budget. Lengths in metres, angles in radians."""

    tip_weight: float = 1.0  # w_i of wrist -> fingertip vectors
    joint_weight: float = 0.25  # w_i of wrist -> other keypoint vectors
    pinch_weight: float = 0.5  # w_i of thumb tip -> fingertip vectors
    weights: dict[str, float] = field(default_factory=dict)  # per WebXR target joint, overrides the above
    anchor_weight: float = 2.0  # lambda_a
    joint_smoothness: float = 2e-4  # lambda_q (per rad^2)
    pose_smoothness: float = 1e-3  # lambda_T
    translation_scale: float = 1.0  # s_t (1/m)
    rotation_scale: float = 0.05  # s_r (m/rad: a radian weighs like 5 cm)
    iterations: int = 3  # fixed budget per frame (warm start)
    init_iterations: int = 12  # budget of the first frame
    damping: float = 1e-3  # initial mu
    reinit_after_s: float = 1.0  # tracking lost this long: start from the rigid fit again


@dataclass
class RetargetResult:
    q: np.ndarray  # (n,) joint targets, action order
    rot: np.ndarray  # (3, 3) wrist rotation, world
    trans: np.ndarray  # (3,) wrist position, world
    cost: float
    iterations: int
    held: bool = False  # True when tracking was lost and the last solution was held

    @property
    def r6(self) -> np.ndarray:
        return np.concatenate([self.rot[:, 0], self.rot[:, 1]])


class Retargeter:
    """Per-operator retargeting state (the warm start); `solve(keypoints)` once per hand frame."""

    def __init__(self, embodiment: str | EmbodimentSpec = "xhand_right", config: RetargeterConfig | None = None):
        self.spec = load_embodiment(embodiment) if isinstance(embodiment, str) else embodiment
        self.config = config or RetargeterConfig()
        cfg, spec = self.config, self.spec
        names = [k for k in spec.keypoints if k in JOINT_INDEX]
        if not names:
            raise ValueError(f"embodiment {spec.name}: no keypoints map WebXR joints to sites")
        self.keypoint_names = names
        self.kin = HandKinematics.from_embodiment(spec, [spec.keypoints[k] for k in names])
        self.n = self.kin.n
        self.lower, self.upper = spec.lower, spec.upper
        self.human_index = np.array([JOINT_INDEX[k] for k in names])
        site_of = {k: i for i, k in enumerate(names)}
        origin = "wrist" if "wrist" in site_of else names[0]
        ro, rt, ho, ht, w = [], [], [], [], []

        def add(a: str, b: str, weight: float) -> None:
            weight = cfg.weights.get(b, weight)
            if weight > 0:
                ro.append(site_of[a]), rt.append(site_of[b])
                ho.append(JOINT_INDEX[a]), ht.append(JOINT_INDEX[b]), w.append(weight)

        for k in names:
            if k != origin:
                add(origin, k, cfg.tip_weight if k in FINGERTIP_JOINTS else cfg.joint_weight)
        if "thumb-tip" in site_of:
            for k in FINGERTIP_JOINTS[1:]:
                if k in site_of:
                    add("thumb-tip", k, cfg.pinch_weight)
        self.vectors = KeypointVectorTerm(np.array(ro), np.array(rt), np.array(ho), np.array(ht), np.array(w),
                                          self.n, len(names))
        anchors = [a for a in spec.anchors if a in site_of] or [origin]
        self.anchor_names = anchors
        self.anchors = AnchorTerm(np.array([site_of[a] for a in anchors]), np.array([JOINT_INDEX[a] for a in anchors]),
                                  cfg.anchor_weight, self.n)
        self.joint_smoothness = JointSmoothnessTerm(cfg.joint_smoothness, self.n)
        self.pose_smoothness = PoseSmoothnessTerm(cfg.pose_smoothness, cfg.translation_scale, cfg.rotation_scale,
                                                  self.n)
        self.terms: list[Term] = [self.vectors, self.anchors, self.joint_smoothness, self.pose_smoothness]
        tips = [site_of[k] for k in FINGERTIP_JOINTS if k in site_of]
        self.fingertip_sites = np.array(tips, dtype=int)
        self.fingertip_joints = np.array([JOINT_INDEX[k] for k in FINGERTIP_JOINTS if k in site_of], dtype=int)
        self.default_q = np.clip(spec.default_pose, self.lower, self.upper)
        dim = self.n + 6
        self._box_lo = np.concatenate([np.zeros(self.n), np.full(3, -0.25), np.full(3, -0.5)])
        self._box_hi = -self._box_lo
        self._qp_step = np.zeros(dim)
        self._qp_scratch = np.zeros(dim * (dim + 7))
        self._qp_index = np.zeros(dim, dtype=np.int32)
        self.reset()

    # ---- state -----------------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the warm start: the next frame is solved from the rigid fit."""
        self.q: np.ndarray | None = None
        self.rot = np.eye(3)
        self.trans = np.zeros(3)
        self._last_tracked: float | None = None

    def set_state(self, q: np.ndarray, rot: np.ndarray, trans: np.ndarray) -> None:
        """Warm-start from a known robot state (a restored takeover state)."""
        self.q = np.clip(np.asarray(q, float), self.lower, self.upper)
        self.rot = lie.gram_schmidt(np.concatenate([rot[:, 0], rot[:, 1]]))
        self.trans = np.asarray(trans, float).copy()

    @property
    def initialised(self) -> bool:
        return self.q is not None

    # ---- solving ---------------------------------------------------------------------------------------------
    def robot_keypoints_world(self, q: np.ndarray, rot: np.ndarray, trans: np.ndarray) -> np.ndarray:
        """(K, 3) robot keypoints R K^R(q) + t, in `keypoint_names` order."""
        return self.kin.evaluate(q, jacobian=False).sites @ rot.T + trans

    def initial_guess(self, human: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = self.default_q.copy()
        robot = self.kin.evaluate(q, jacobian=False).sites
        if len(robot) >= 3:
            rot, trans = lie.kabsch(robot, human[self.human_index])
        else:
            rot, trans = np.eye(3), human[self.human_index[0]] - robot[0]
        return q, rot, trans

    def solve(self, human: np.ndarray, timestamp: float | None = None, tracked: bool = True) -> RetargetResult:
        """Retarget one frame of calibrated human keypoints (25, 3), world frame.

        `tracked=False` (hand tracking lost) holds the last solution and returns it with `held=True`.
        """
        now = time.monotonic() if timestamp is None else float(timestamp)
        if not tracked:
            if self.q is None:
                q, rot, trans = self.default_q.copy(), self.rot, self.trans
            else:
                q, rot, trans = self.q, self.rot, self.trans
            return RetargetResult(q.copy(), rot.copy(), trans.copy(), float("nan"), 0, held=True)
        budget = self.config.iterations
        lost_for = None if self._last_tracked is None else now - self._last_tracked
        if self.q is None or (lost_for is not None and lost_for > self.config.reinit_after_s):
            self.q, self.rot, self.trans = self.initial_guess(human)
            budget = self.config.init_iterations
        self._last_tracked = now
        q, rot, trans, cost, iters = self._lm(human, self.q, self.rot, self.trans, budget)
        self.q, self.rot, self.trans = q, rot, trans
        return RetargetResult(q.copy(), rot.copy(), trans.copy(), cost, iters)

    def _residual(self, ev: Evaluation) -> np.ndarray:
        return np.concatenate([t.compute_residual(ev) for t in self.terms])

    def _lm(self, human, q0, rot0, trans0, budget):
        n = self.n
        target = FrameTarget(human, q0, rot0, trans0)
        for term in self.terms:
            term.set_target(target)
        q, rot, trans = q0, rot0, trans0
        kin = self.kin.evaluate(q)
        ev = Evaluation(q, rot, trans, kin.sites, kin.jac)
        r = self._residual(ev)
        cost = float(r @ r)
        mu = self.config.damping
        box_lo, box_hi = self._box_lo, self._box_hi
        step, scratch, index = self._qp_step, self._qp_scratch, self._qp_index
        hess = grad = None
        for it in range(budget):
            if hess is None:
                jac = np.concatenate([t.compute_jacobian(ev) for t in self.terms])
                hess = jac.T @ jac
                grad = jac.T @ r
                diag = hess.flat[:: n + 7].copy()
            damped = hess.copy()
            damped.flat[:: n + 7] += mu * diag + 1e-9
            np.subtract(self.lower, q, out=box_lo[:n])
            np.subtract(self.upper, q, out=box_hi[:n])
            step.fill(0.0)
            mujoco.mju_boxQP(step, scratch, index, damped, grad, box_lo, box_hi)
            q_new = np.minimum(np.maximum(q + step[:n], self.lower), self.upper)
            trans_new = trans + step[n:n + 3]
            rot_step = rot @ lie.so3_exp(step[n + 3:])
            rot_new = lie.gram_schmidt(np.concatenate([rot_step[:, 0], rot_step[:, 1]]))
            kin = self.kin.evaluate(q_new, jacobian=it < budget - 1)
            ev_new = Evaluation(q_new, rot_new, trans_new, kin.sites, kin.jac)
            r_new = self._residual(ev_new)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                q, rot, trans, ev, r, cost = q_new, rot_new, trans_new, ev_new, r_new, cost_new
                mu = max(mu / 3.0, 1e-7)
                hess = None
            else:
                mu *= 5.0
        return q, rot, trans, cost, budget

    def fingertip_error(self, result: RetargetResult, human: np.ndarray) -> float:
        """Mean distance (m) between robot and human fingertips in the world frame."""
        if len(self.fingertip_sites) == 0:
            return float("nan")
        robot = self.robot_keypoints_world(result.q, result.rot, result.trans)[self.fingertip_sites]
        return float(np.linalg.norm(robot - human[self.fingertip_joints], axis=1).mean())
