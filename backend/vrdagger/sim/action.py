"""The action interface (paper, Sec. Policy Learning): hand joint targets and a wrist pose command.

Layout of one action vector a in R^(n + 9), n = number of actuated hand joints:

    a[0:n]       hand joint targets (rad, or m for a gripper); clipped to the joint limits
    a[n:n+3]     wrist position command p
    a[n+3:n+9]   wrist rotation command r6 (6D: first two columns of a rotation matrix, Gram-Schmidt)

Wrist modes:

* ``delta`` (policies, the default): (p, r6) is a pose *in the current end-effector frame* (R_ee, p_ee), the
  wrist's measured pose. The wrist target is  p* = p_ee + R_ee p,  R* = R_ee R(r6).  The step is limited to
  `max_delta_pos` metres and `max_delta_rot` radians (the rotation's angle is scaled down, its axis kept).
* ``absolute`` (teleoperation): (p, r6) is the wrist target in the world frame.

The target is clipped into the task's workspace box and written to the wrist mocap body, which drives the hand
through a 6-DoF weld. Validation broadcasts over a leading batch dimension.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from vrdagger.geometry.rotations import (
    gram_schmidt,
    mat_to_r6,
    r6_degenerate,
)

WRIST_MODES = ("delta", "absolute")


class ActionError(ValueError):
    """An action the environment refuses; the environment's state is unchanged."""


@dataclass(frozen=True)
class ActionLayout:
    n_joints: int

    @property
    def dim(self) -> int:
        return self.n_joints + 9

    @property
    def hand(self) -> slice:
        return slice(0, self.n_joints)

    @property
    def wrist_pos(self) -> slice:
        return slice(self.n_joints, self.n_joints + 3)

    @property
    def wrist_rot6d(self) -> slice:
        return slice(self.n_joints + 3, self.n_joints + 9)

    def pack(self, hand: np.ndarray, wrist_pos: np.ndarray, wrist_rot: np.ndarray) -> np.ndarray:
        """Build actions from joint targets (..., n), positions (..., 3) and rotation matrices (..., 3, 3)."""
        return np.concatenate(
            [np.asarray(hand, dtype=np.float64), np.asarray(wrist_pos, dtype=np.float64), mat_to_r6(wrist_rot)], axis=-1
        )

    def validate(self, action: object, batch: int | None = None) -> np.ndarray:
        """Return the action as float64 or raise ActionError saying what is wrong (shape, NaN/inf, 6D)."""
        try:
            arr = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ActionError(f"action is not numeric: {exc}") from None
        expected = (self.dim,) if batch is None else (batch, self.dim)
        if arr.shape != expected:
            raise ActionError(
                f"action has shape {arr.shape}, expected {expected} "
                f"({self.n_joints} joint targets + 3 wrist position + 6 wrist rotation)"
            )
        if not np.all(np.isfinite(arr)):
            bad = np.argwhere(~np.isfinite(arr.reshape(-1, self.dim)))[0]
            raise ActionError(f"action contains NaN or inf (first at index {int(bad[-1])})")
        if np.any(r6_degenerate(arr[..., self.wrist_rot6d])):
            raise ActionError("action's 6D wrist rotation is degenerate (zero or parallel columns)")
        return arr


@dataclass(frozen=True, eq=False)
class WristLimits:
    """What bounds a wrist command: the step in ``delta`` mode (metres, radians) and the workspace box (world)."""

    max_delta_pos: float
    max_delta_rot: float
    lo: np.ndarray
    hi: np.ndarray


def _gram_schmidt_quat(r6: np.ndarray) -> np.ndarray:
    """One 6D rotation -> quaternion, with scalar routines (fast for a single action)."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, gram_schmidt(r6).reshape(9))
    return quat


def wrist_target(
    action: np.ndarray, layout: ActionLayout, ee_pos: np.ndarray, ee_quat: np.ndarray, mode: str, limits: WristLimits
) -> tuple[np.ndarray, np.ndarray]:
    """(target position (3,), target quaternion (4,)) for one validated action, see the module doc (scalar MuJoCo
    routines: an environment steps one action at a time, and they are fast for one)."""
    p = action[layout.wrist_pos].copy()
    q = _gram_schmidt_quat(action[layout.wrist_rot6d])
    max_delta_pos, max_delta_rot = limits.max_delta_pos, limits.max_delta_rot
    if mode == "delta":
        norm = float(np.sqrt(p @ p))
        if norm > max_delta_pos:
            p *= max_delta_pos / norm
        if q[0] < 0:
            q = -q
        angle = 2.0 * float(np.arccos(min(1.0, q[0])))
        if angle > max_delta_rot:
            s = float(np.sqrt(q[1:] @ q[1:]))
            half = 0.5 * max_delta_rot
            q = np.concatenate([[np.cos(half)], q[1:] / s * np.sin(half)])
        world = np.empty(3)
        mujoco.mju_rotVecQuat(world, p, ee_quat)
        pos = ee_pos + world
        out = np.empty(4)
        mujoco.mju_mulQuat(out, ee_quat, q)
        mujoco.mju_normalize4(out)
        q = out
    elif mode == "absolute":
        pos = p
    else:
        raise ActionError(f"wrist mode must be one of {WRIST_MODES}, got {mode!r}")
    return np.minimum(np.maximum(pos, limits.lo), limits.hi), q
