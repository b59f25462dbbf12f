"""The terms of the retargeting objective (paper Eq. 1), one per file, each a weighted least-squares residual.

Every term exposes ``compute_residual(ev) -> r (m,)`` and ``compute_jacobian(ev) -> J (m, n + 6)`` at an
`Evaluation` ``ev`` (joint vector q, wrist rotation R and translation t, robot keypoint positions and their
joint Jacobians in the wrist frame, the human keypoints of this frame and the previous solution). The columns
of J are ``[dq (n) | dt (3, world) | dw (3, wrist frame)]``: the wrist is perturbed as

    t <- t + dt,     R <- R exp([dw]x)

(a right perturbation of R, the tangent space of the 6D chart). The objective is sum over terms of |r|^2.
"""

from vrdagger.retarget.terms.anchor import AnchorTerm
from vrdagger.retarget.terms.base import Evaluation, FrameTarget, Term
from vrdagger.retarget.terms.joint_smoothness import JointSmoothnessTerm
from vrdagger.retarget.terms.keypoint_vector import KeypointVectorTerm
from vrdagger.retarget.terms.pose_smoothness import PoseSmoothnessTerm

__all__ = [
    "AnchorTerm",
    "Evaluation",
    "FrameTarget",
    "JointSmoothnessTerm",
    "KeypointVectorTerm",
    "PoseSmoothnessTerm",
    "Term",
]
