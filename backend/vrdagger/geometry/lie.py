"""SO(3) and SE(3): the exponential and logarithm maps, their Jacobians, and the compiled kernels behind them.

Conventions (Barfoot, "State Estimation for Robotics", and mink's `lie/`):

* ``hat(w)`` is the skew matrix [w]x with [w]x v = w x v.
* ``so3_exp(w) = I + sin(th)/th [w]x + (1 - cos th)/th^2 [w]x^2`` (Rodrigues), th = |w|; ``so3_log`` its inverse
  with |w| <= pi.
* The left Jacobian of SO(3) ``J_l(w) = I + (1 - cos th)/th^2 [w]x + (th - sin th)/th^3 [w]x^2`` and
  ``J_r(w) = J_l(-w)``.
* A tangent vector of SE(3) is ``xi = (rho, phi)`` (translation part first). ``se3_exp(xi) = (exp(phi),
  J_l(phi) rho)`` and ``se3_log`` inverts it: ``phi = log R``, ``rho = J_l(phi)^-1 t``.
* The right Jacobian of SE(3) maps a right perturbation ``T exp(delta)`` to a change of ``log``:
  ``log(T exp(delta)) ~= log(T) + J_r(xi)^-1 delta``. ``se3_right_jacobian_inverse`` returns ``J_r(xi)^-1``
  in closed form (block upper-triangular with the Q matrix of Barfoot eq. 7.86); the solver uses its series
  ``se3_right_jacobian_inverse_series`` and a test checks one against the other.

The exp/log maps are numba kernels on one 3-vector / 3x3 matrix (the retargeter calls them every iteration);
`so3_exp_many` / `so3_log_many` run them over rows and back the batched numpy API of
`vrdagger.geometry.rotations` (`rotvec_to_mat`, `mat_to_rotvec`), so each map has one implementation.
`se3_exp` and the closed-form Jacobians are plain numpy: only tests call them, as references.
Small angles use Taylor series so every function is smooth through zero.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# hat(v).reshape(9) = v @ HAT_MAP: builds the skew matrices of many vectors with one matmul
HAT_MAP = np.zeros((3, 9))
for _row, _col, _k, _sign in ((0, 1, 2, -1), (0, 2, 1, 1), (1, 0, 2, 1), (1, 2, 0, -1), (2, 0, 1, -1), (2, 1, 0, 1)):
    HAT_MAP[_k, 3 * _row + _col] = _sign


def hat(w: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3): [w]x, the skew-symmetric matrix of each w."""
    w = np.asarray(w, dtype=np.float64)
    return (w @ HAT_MAP).reshape(w.shape[:-1] + (3, 3))


@njit(cache=True)
def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrix exp([w]x) of one rotation vector (Rodrigues, scalar arithmetic; compiled)."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    th2 = x * x + y * y + z * z
    if th2 < 1e-12:
        a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = 1.0 - b * (y * y + z * z), b * x * y - a * z, b * x * z + a * y
    out[1, 0], out[1, 1], out[1, 2] = b * x * y + a * z, 1.0 - b * (x * x + z * z), b * y * z - a * x
    out[2, 0], out[2, 1], out[2, 2] = b * x * z - a * y, b * y * z + a * x, 1.0 - b * (x * x + y * y)
    return out


@njit(cache=True)
def so3_log(r: np.ndarray) -> np.ndarray:
    """Rotation vector w with exp([w]x) = r, |w| <= pi (compiled: the retargeter calls it every iteration)."""
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    cos = max(-1.0, min(1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)))
    th = math.acos(cos)
    if th < 1e-4:  # th/sin(th) ~= 1 + th^2/6
        return 0.5 * (1.0 + th * th / 6.0) * vee
    if math.pi - th >= 1e-4:
        return th / (2.0 * math.sin(th)) * vee
    # near pi the antisymmetric part vanishes: the axis a comes from the symmetric part, (R + R^T)/2 + I ~ 2 a a^T
    b = 0.5 * (r + r.T) + np.eye(3)
    i = int(np.argmax(np.diag(b)))
    axis = b[:, i] / math.sqrt(b[0, i] * b[0, i] + b[1, i] * b[1, i] + b[2, i] * b[2, i])
    if vee[0] * axis[0] + vee[1] * axis[1] + vee[2] * axis[2] < 0:
        axis = -axis
    return axis * th


@njit(cache=True)
def so3_exp_many(w: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vectors -> (N, 3, 3) matrices, `so3_exp` row by row."""
    out = np.empty((w.shape[0], 3, 3))
    for k in range(w.shape[0]):
        out[k] = so3_exp(w[k])
    return out


@njit(cache=True)
def so3_log_many(r: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations -> (N, 3) rotation vectors, `so3_log` one by one."""
    out = np.empty((r.shape[0], 3))
    for k in range(r.shape[0]):
        out[k] = so3_log(r[k])
    return out


def so3_left_jacobian(w: np.ndarray) -> np.ndarray:
    th2 = float(w @ w)
    k = hat(w)
    if th2 < 1e-12:
        return np.eye(3) + 0.5 * k + (k @ k) / 6.0
    th = math.sqrt(th2)
    return np.eye(3) + ((1.0 - math.cos(th)) / th2) * k + ((th - math.sin(th)) / (th2 * th)) * (k @ k)


@njit(cache=True)
def _left_jacobian_inverse_coefficient(th2: float) -> float:
    """c in J_l(w)^-1 = I - 1/2 [w]x + c [w]x^2: c = 1/th^2 - (1 + cos th) / (2 th sin th), -> 1/12 at 0."""
    if th2 < 1e-8:
        return 1.0 / 12.0
    th = math.sqrt(th2)
    return 1.0 / th2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))


def so3_left_jacobian_inverse(w: np.ndarray) -> np.ndarray:
    k = hat(w)
    return np.eye(3) - 0.5 * k + _left_jacobian_inverse_coefficient(float(w @ w)) * (k @ k)


@njit(cache=True)
def se3_log(r: np.ndarray, t: np.ndarray) -> np.ndarray:
    """xi = (rho, phi) in R^6 with se3_exp(xi) = (r, t): phi = log r, rho = J_l(phi)^-1 t (compiled)."""
    phi = so3_log(r)
    x, y, z = phi[0], phi[1], phi[2]
    tx, ty, tz = t[0], t[1], t[2]
    c = _left_jacobian_inverse_coefficient(x * x + y * y + z * z)
    # J_l^-1 t = t - 1/2 phi x t + c phi x (phi x t), without building the matrix
    cx, cy, cz = y * tz - z * ty, z * tx - x * tz, x * ty - y * tx
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return np.array([tx - 0.5 * cx + c * ccx, ty - 0.5 * cy + c * ccy, tz - 0.5 * cz + c * ccz, x, y, z])


@njit(cache=True)
def _hat_into(out: np.ndarray, r: int, c: int, x: float, y: float, z: float) -> None:
    """out[r:r+3, c:c+3] = [(x, y, z)]x (`hat` for compiled code: writes the block in place)."""
    out[r, c + 1], out[r, c + 2] = -z, y
    out[r + 1, c], out[r + 1, c + 2] = z, -x
    out[r + 2, c], out[r + 2, c + 1] = -y, x


@njit(cache=True)
def se3_adjoint_algebra(xi: np.ndarray) -> np.ndarray:
    """ad(xi) = [[phi^, rho^], [0, phi^]] for xi = (rho, phi): [xi, eta] = ad(xi) eta (compiled)."""
    out = np.zeros((6, 6))
    _hat_into(out, 0, 0, xi[3], xi[4], xi[5])
    _hat_into(out, 3, 3, xi[3], xi[4], xi[5])
    _hat_into(out, 0, 3, xi[0], xi[1], xi[2])
    return out


@njit(cache=True)
def se3_right_jacobian_inverse_series(xi: np.ndarray) -> np.ndarray:
    """J_r(xi)^-1 ~= I + ad/2 + ad^2/12 (the Bernoulli series to second order; error O(|xi|^4); compiled: the
    retargeter's Jacobian kernel calls it every iteration)."""
    ad = se3_adjoint_algebra(xi)
    return np.eye(6) + 0.5 * ad + (ad @ ad) / 12.0


def se3_exp(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, translation) of exp(xi), xi = (rho, phi)."""
    rho, phi = xi[:3], xi[3:]
    return so3_exp(phi), so3_left_jacobian(phi) @ rho


def _q_matrix(rho: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Barfoot's Q(rho, phi), the off-diagonal block of the SE(3) left Jacobian."""
    p, f = hat(rho), hat(phi)
    th2 = float(phi @ phi)
    fp, pf = f @ p, p @ f
    fpf = fp @ f
    if th2 < 1e-8:  # series: c1 -> 1/6, c2 -> 1/24, c3 -> 1/120 ... (Barfoot 7.86 limits)
        c1, c2, c3 = 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0
    else:
        th = math.sqrt(th2)
        s, c = math.sin(th), math.cos(th)
        c1 = (th - s) / (th2 * th)
        c2 = (th2 / 2.0 + c - 1.0) / (th2 * th2)
        c3 = (2.0 * th - 3.0 * s + th * c) / (2.0 * th2 * th2 * th)
    return 0.5 * p + c1 * (fp + pf + fpf) + c2 * (f @ fp + pf @ f - 3.0 * fpf) + c3 * (fpf @ f + f @ fpf)


def se3_right_jacobian_inverse(xi: np.ndarray) -> np.ndarray:
    """J_r(xi)^-1 = J_l(-xi)^-1 = [[J^-1, -J^-1 Q J^-1], [0, J^-1]] with J = J_l(-phi), Q = Q(-rho, -phi)."""
    rho, phi = -xi[:3], -xi[3:]
    jinv = so3_left_jacobian_inverse(phi)
    out = np.zeros((6, 6))
    out[:3, :3] = jinv
    out[3:, 3:] = jinv
    out[:3, 3:] = -jinv @ _q_matrix(rho, phi) @ jinv
    return out
