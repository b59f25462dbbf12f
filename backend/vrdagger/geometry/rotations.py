"""Rotations in the representations the project stores and exchanges, batched over leading dimensions.

* The continuous 6D representation (Zhou et al., CVPR 2019): a rotation matrix R = [r1 r2 r3] is represented by
  its first two columns, r6 = (r1, r2) in R^6. The inverse map is Gram-Schmidt:

      b1 = a1 / |a1|,   b2 = (a2 - (b1 . a2) b1) / |a2 - (b1 . a2) b1|,   b3 = b1 x b2,

  which is continuous everywhere except where a1 = 0 or a2 is parallel to a1. `r6_to_mat` is the batched,
  checked map (it rejects those); `gram_schmidt` is the same map for one 6-vector in scalar arithmetic, unchecked:
  the fast path for code that runs it every step on vectors already known to be valid.
* Quaternions are (w, x, y, z), MuJoCo's order.
* Rotation vectors (axis * angle): `rotvec_to_mat` / `mat_to_rotvec` are the SO(3) exponential and logarithm,
  run over rows by the compiled kernels of `vrdagger.geometry.lie` (one implementation of each map).

Every function except `gram_schmidt` broadcasts over leading dimensions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

from vrdagger.geometry.lie import so3_exp_many, so3_log_many

IDENTITY_R6 = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0])


def mat_to_r6(mat: ArrayLike) -> np.ndarray:
    """(..., 3, 3) -> (..., 6): the first two columns, concatenated."""
    mat = np.asarray(mat, dtype=np.float64)
    return np.concatenate([mat[..., :, 0], mat[..., :, 1]], axis=-1)


def r6_degenerate(r6: ArrayLike) -> np.ndarray:
    """(..., 6) -> (...,) bool: True where Gram-Schmidt is undefined (a zero or parallel pair of columns)."""
    r6 = np.asarray(r6, dtype=np.float64)
    if r6.ndim == 0 or r6.shape[-1] != 6:
        raise ValueError(f"6D rotations must have shape (..., 6), got {r6.shape}")
    return _degenerate_rows(np.ascontiguousarray(r6.reshape(-1, 6))).reshape(r6.shape[:-1])


@njit(cache=True)
def _degenerate_rows(r6: np.ndarray) -> np.ndarray:
    """|a1| < 1e-6 or |a1 x a2| < 1e-6 |a1| |a2|, row by row (compiled: it checks every action, and
    scalar arithmetic in a loop has none of numpy's per-call overhead)."""
    out = np.empty(r6.shape[0], np.bool_)
    for k in range(r6.shape[0]):
        a, b, c, d, e, f = r6[k, 0], r6[k, 1], r6[k, 2], r6[k, 3], r6[k, 4], r6[k, 5]
        n1 = math.sqrt(a * a + b * b + c * c)
        n2 = math.sqrt(d * d + e * e + f * f)
        cx, cy, cz = b * f - c * e, c * d - a * f, a * e - b * d
        out[k] = n1 < 1e-6 or math.sqrt(cx * cx + cy * cy + cz * cz) < 1e-6 * max(n1 * n2, 1e-12)
    return out


def r6_to_mat(r6: ArrayLike) -> np.ndarray:
    """(..., 6) -> (..., 3, 3) by Gram-Schmidt; raises ValueError on a degenerate input."""
    r6 = np.asarray(r6, dtype=np.float64)
    if np.any(r6_degenerate(r6)):
        raise ValueError("6D rotation is degenerate: its two 3-vectors must be non-zero and not parallel")
    a1, a2 = r6[..., 0:3], r6[..., 3:6]
    b1 = a1 / np.linalg.norm(a1, axis=-1, keepdims=True)
    a2p = a2 - np.sum(b1 * a2, axis=-1, keepdims=True) * b1
    b2 = a2p / np.linalg.norm(a2p, axis=-1, keepdims=True)
    b3 = np.cross(b1, b2)
    return np.stack([b1, b2, b3], axis=-1)


def gram_schmidt(r6: np.ndarray) -> np.ndarray:
    """One 6-vector -> 3x3 rotation (columns b1, b2, b1 x b2), unchecked: `r6_to_mat` for a single valid input
    in scalar arithmetic, which for one vector avoids the batched map's numpy per-call overhead (it runs every
    recorded step)."""
    a, b, c, d, e, f = (float(v) for v in r6)
    n1 = math.sqrt(a * a + b * b + c * c)
    a, b, c = a / n1, b / n1, c / n1
    dot = a * d + b * e + c * f
    d, e, f = d - dot * a, e - dot * b, f - dot * c
    n2 = math.sqrt(d * d + e * e + f * f)
    d, e, f = d / n2, e / n2, f / n2
    return np.array([[a, d, b * f - c * e], [b, e, c * d - a * f], [c, f, a * e - b * d]])


def quat_to_mat(quat: ArrayLike) -> np.ndarray:
    """(..., 4) unit quaternion (w, x, y, z) -> (..., 3, 3)."""
    q = np.asarray(quat, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def mat_to_quat(mat: ArrayLike) -> np.ndarray:
    """(..., 3, 3) rotation -> (..., 4) quaternion (w, x, y, z) with w >= 0.

    With t_w = 1 + tr R, t_x = 1 + R00 - R11 - R22 (and so on, t_i = 4 q_i^2), the component with the largest
    t_i is computed from its square root and the others from the off-diagonal sums/differences divided by it.
    """
    m = np.asarray(mat, dtype=np.float64)
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    t = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], -1)
    cand = np.stack(
        [
            np.stack([t[..., 0], m21 - m12, m02 - m20, m10 - m01], -1),
            np.stack([m21 - m12, t[..., 1], m01 + m10, m02 + m20], -1),
            np.stack([m02 - m20, m01 + m10, t[..., 2], m12 + m21], -1),
            np.stack([m10 - m01, m02 + m20, m12 + m21, t[..., 3]], -1),
        ],
        -2,
    )
    best = np.argmax(t, axis=-1)
    q = np.take_along_axis(cand, best[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def quat_mul(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Hamilton product a * b of (..., 4) quaternions (w, x, y, z)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        -1,
    )


def axis_angle_to_mat(axis: ArrayLike, angle: ArrayLike) -> np.ndarray:
    """Rotation by `angle` (radians) about `axis` (..., 3), which need not be unit length."""
    axis = np.asarray(axis, dtype=np.float64)
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError("rotation axis is zero: an axis-angle rotation needs a non-zero axis")
    unit = axis / norm
    return rotvec_to_mat(unit * np.asarray(angle, dtype=np.float64)[..., None])


def rotvec_to_mat(vec: ArrayLike) -> np.ndarray:
    """(..., 3) rotation vector (axis * angle) -> (..., 3, 3), the SO(3) exponential."""
    vec = np.asarray(vec, dtype=np.float64)
    if vec.ndim == 0 or vec.shape[-1] != 3:
        raise ValueError(f"rotation vectors must have shape (..., 3), got {vec.shape}")
    return so3_exp_many(np.ascontiguousarray(vec.reshape(-1, 3))).reshape(vec.shape[:-1] + (3, 3))


def mat_to_rotvec(mat: ArrayLike) -> np.ndarray:
    """(..., 3, 3) -> (..., 3) rotation vector with angle in [0, pi], the SO(3) logarithm."""
    mat = np.asarray(mat, dtype=np.float64)
    if mat.shape[-2:] != (3, 3):
        raise ValueError(f"rotation matrices must have shape (..., 3, 3), got {mat.shape}")
    return so3_log_many(np.ascontiguousarray(mat.reshape(-1, 3, 3))).reshape(mat.shape[:-2] + (3,))
