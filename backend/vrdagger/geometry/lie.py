"""Small Lie-group helpers for SO(3) and SE(3), written for 3-vectors and 3x3 matrices (no batching).

Conventions (Barfoot, "State Estimation for Robotics", and mink's `lie/`):

* ``hat(w)`` is the skew matrix [w]x with [w]x v = w x v.
* ``so3_exp(w) = I + sin(th)/th [w]x + (1 - cos th)/th^2 [w]x^2`` (Rodrigues), th = |w|; ``so3_log`` its inverse.
* The left Jacobian of SO(3) ``J_l(w) = I + (1 - cos th)/th^2 [w]x + (th - sin th)/th^3 [w]x^2`` and
  ``J_r(w) = J_l(-w)``.
* A tangent vector of SE(3) is ``xi = (rho, phi)`` (translation part first). ``se3_exp(xi) = (exp(phi),
  J_l(phi) rho)`` and ``se3_log`` inverts it: ``phi = log R``, ``rho = J_l(phi)^-1 t``.
* The right Jacobian of SE(3) maps a right perturbation ``T exp(delta)`` to a change of ``log``:
  ``log(T exp(delta)) ~= log(T) + J_r(xi)^-1 delta``. ``se3_right_jacobian_inverse`` returns ``J_r(xi)^-1``
  in closed form (block upper-triangular with the Q matrix of Barfoot eq. 7.86).

Small angles use Taylor series so every function is smooth through zero.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_SMALL = 1e-6


def hat(w: np.ndarray) -> np.ndarray:
    """[w]x, the 3x3 skew-symmetric matrix of w."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def hat_batch(w: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) skew matrices."""
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrix exp([w]x) (Rodrigues), in scalar arithmetic (this runs in the solver's inner loop)."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    th2 = x * x + y * y + z * z
    if th2 < 1e-12:
        a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    return np.array([
        [1.0 - b * (y * y + z * z), b * x * y - a * z, b * x * z + a * y],
        [b * x * y + a * z, 1.0 - b * (x * x + z * z), b * y * z - a * x],
        [b * x * z - a * y, b * y * z + a * x, 1.0 - b * (x * x + y * y)],
    ])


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
    # near pi the antisymmetric part vanishes: the axis comes from the symmetric part
    b = 0.5 * (r + np.eye(3))
    i = int(np.argmax(np.diag(b)))
    axis = b[:, i] / math.sqrt(max(b[i, i], 1e-12))
    if vee[0] * axis[0] + vee[1] * axis[1] + vee[2] * axis[2] < 0:
        axis = -axis
    return axis * th


def so3_left_jacobian(w: np.ndarray) -> np.ndarray:
    th2 = float(w @ w)
    k = hat(w)
    if th2 < _SMALL**2:
        return np.eye(3) + 0.5 * k + (k @ k) / 6.0
    th = math.sqrt(th2)
    return np.eye(3) + ((1.0 - math.cos(th)) / th2) * k + ((th - math.sin(th)) / (th2 * th)) * (k @ k)


def so3_left_jacobian_inverse(w: np.ndarray) -> np.ndarray:
    """J_l(w)^-1 = I - 1/2 [w]x + (1/th^2 - (1 + cos th) / (2 th sin th)) [w]x^2."""
    th2 = float(w @ w)
    k = hat(w)
    if th2 < 1e-8:
        return np.eye(3) - 0.5 * k + (k @ k) / 12.0
    th = math.sqrt(th2)
    coef = 1.0 / th2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    return np.eye(3) - 0.5 * k + coef * (k @ k)


@njit(cache=True)
def se3_log(r: np.ndarray, t: np.ndarray) -> np.ndarray:
    """xi = (rho, phi) in R^6 with se3_exp(xi) = (r, t): phi = log r, rho = J_l(phi)^-1 t (compiled)."""
    phi = so3_log(r)
    x, y, z = phi[0], phi[1], phi[2]
    tx, ty, tz = t[0], t[1], t[2]
    th2 = x * x + y * y + z * z
    if th2 < 1e-8:
        c = 1.0 / 12.0
    else:
        th = math.sqrt(th2)
        c = 1.0 / th2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    # J_l^-1 t = t - 1/2 phi x t + c phi x (phi x t)
    cx, cy, cz = y * tz - z * ty, z * tx - x * tz, x * ty - y * tx
    ccx, ccy, ccz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return np.array([tx - 0.5 * cx + c * ccx, ty - 0.5 * cy + c * ccy, tz - 0.5 * cz + c * ccz, x, y, z])


@njit(cache=True)
def _hat_into(out: np.ndarray, r: int, c: int, x: float, y: float, z: float) -> None:
    """out[r:r+3, c:c+3] = [(x, y, z)]x."""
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
    rho, phi = xi[:3], xi[3:]
    return so3_exp(phi), so3_left_jacobian(phi) @ rho


def se3_relative(r_prev: np.ndarray, t_prev: np.ndarray, r: np.ndarray, t: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """T_prev^-1 T as (rotation, translation)."""
    return r_prev.T @ r, r_prev.T @ (t - t_prev)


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
    return (0.5 * p + c1 * (fp + pf + fpf) + c2 * (f @ fp + pf @ f - 3.0 * fpf)
            + c3 * (fpf @ f + f @ fpf))


def se3_left_jacobian(xi: np.ndarray) -> np.ndarray:
    rho, phi = xi[:3], xi[3:]
    jl = so3_left_jacobian(phi)
    out = np.zeros((6, 6))
    out[:3, :3] = jl
    out[3:, 3:] = jl
    out[:3, 3:] = _q_matrix(rho, phi)
    return out


def se3_left_jacobian_inverse(xi: np.ndarray) -> np.ndarray:
    rho, phi = xi[:3], xi[3:]
    jinv = so3_left_jacobian_inverse(phi)
    out = np.zeros((6, 6))
    out[:3, :3] = jinv
    out[3:, 3:] = jinv
    out[:3, 3:] = -jinv @ _q_matrix(rho, phi) @ jinv
    return out


def se3_right_jacobian_inverse(xi: np.ndarray) -> np.ndarray:
    """J_r(xi)^-1 = J_l(-xi)^-1."""
    return se3_left_jacobian_inverse(-xi)


def gram_schmidt(r6: np.ndarray) -> np.ndarray:
    """The 6D rotation chart (Zhou et al.): first two columns -> rotation matrix (columns b1, b2, b1 x b2)."""
    a, b, c, d, e, f = (float(v) for v in r6)
    n1 = math.sqrt(a * a + b * b + c * c)
    a, b, c = a / n1, b / n1, c / n1
    dot = a * d + b * e + c * f
    d, e, f = d - dot * a, e - dot * b, f - dot * c
    n2 = math.sqrt(d * d + e * e + f * f)
    d, e, f = d / n2, e / n2, f / n2
    return np.array([[a, d, b * f - c * e], [b, e, c * d - a * f], [c, f, a * e - b * d]])


def kabsch(source: np.ndarray, target: np.ndarray, weights: np.ndarray | None = None
           ) -> tuple[np.ndarray, np.ndarray]:
    """Rigid (R, t) minimising sum_k w_k |R source_k + t - target_k|^2 (points (K, 3))."""
    w = np.ones(len(source)) if weights is None else np.asarray(weights, float)
    w = w / w.sum()
    cs, ct = w @ source, w @ target
    h = ((source - cs) * w[:, None]).T @ (target - ct)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return r, ct - r @ cs
