"""The arithmetic of the stacked problem and of the LM step, compiled with numba.

At Eq. 1's size (87 residual rows and 18 unknowns for the XHand) numpy's per-call overhead, not arithmetic, was the
solver's cost: each Levenberg-Marquardt iteration made dozens of small numpy calls. Each function here replaces a
run of those calls with one (the solver's time per frame is in docs/benchmarks/retarget.json). The layout is
`StackedProblem`'s (its docstring has the maths); the MuJoCo calls (kinematics, site Jacobians, the box-constrained
QP) stay where they were. A test checks cost, J^T J and J^T r against the terms (`vrdagger.retarget.terms`) at
random points.

`cache=True` keeps the machine code beside the module: the first import on a machine compiles (seconds), later
processes load it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vrdagger.geometry.lie import se3_log, se3_right_jacobian_inverse_series


def sparse_rows(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A matrix whose rows have few nonzeros (C: an incidence row has two, an anchor row one) as (index, weight)
    arrays of shape (rows, most nonzeros in a row), padded with weight 0."""
    width = max(1, int((c != 0).sum(axis=1).max()))
    index, weight = np.zeros((len(c), width), np.int64), np.zeros((len(c), width))
    for i, row in enumerate(c):
        nonzero = np.flatnonzero(row)
        index[i, : len(nonzero)], weight[i, : len(nonzero)] = nonzero, row[nonzero]
    return index, weight


@njit(cache=True)
def residual(
    sites, c_index, c_weight, c_t, goal, rot, trans, q, q_prev, sqrt_lq, rot_prev, trans_prev, pose_scale, p, r, xi
) -> float:
    """Fill r = [R P_i + c_i t - G_i ; sqrt(lq) (q - q_prev) ; S log(T_prev^-1 T)], with P = C sites into p and
    the pose log into xi. Returns |r|^2. C is given by its nonzeros per row (`sparse_rows`)."""
    npt, nnz = c_index.shape
    n = q.shape[0]
    for i in range(npt):
        for a in range(3):
            s = 0.0
            for e in range(nnz):
                s += c_weight[i, e] * sites[c_index[i, e], a]
            p[i, a] = s
    for i in range(npt):
        for a in range(3):
            r[3 * i + a] = (
                rot[a, 0] * p[i, 0] + rot[a, 1] * p[i, 1] + rot[a, 2] * p[i, 2] + c_t[i] * trans[a] - goal[i, a]
            )
    base = 3 * npt
    for j in range(n):
        r[base + j] = sqrt_lq * (q[j] - q_prev[j])
    rel_rot = np.empty((3, 3))
    rel_trans = np.empty(3)
    for a in range(3):
        for b in range(3):
            rel_rot[a, b] = rot_prev[0, a] * rot[0, b] + rot_prev[1, a] * rot[1, b] + rot_prev[2, a] * rot[2, b]
        rel_trans[a] = (
            rot_prev[0, a] * (trans[0] - trans_prev[0])
            + rot_prev[1, a] * (trans[1] - trans_prev[1])
            + rot_prev[2, a] * (trans[2] - trans_prev[2])
        )
    xi[:] = se3_log(rel_rot, rel_trans)
    for j in range(6):
        r[base + n + j] = pose_scale[j] * xi[j]
    cost = 0.0
    for j in range(r.shape[0]):
        cost += r[j] * r[j]
    return cost


@njit(cache=True)
def jacobian(site_jac, c_index, c_weight, rot, p, xi, pose_scale, n, jac, r, hess, grad) -> None:
    """The varying blocks of J (the constant ones were set once) at the point whose residual is r, then
    hess = J^T J and grad = J^T r.

    Point rows: d/dq = R (C dS/dq)_i, d/dw = -R [P_i]x. Pose rows: S J_r(xi)^-1 (the series of
    `lie.se3_right_jacobian_inverse_series`, as `PoseSmoothnessTerm`) with the translation block rotated into the
    world frame (t <- t + dt)."""
    npt, nnz = c_index.shape
    cj = np.empty((3, n))
    for i in range(npt):
        for a in range(3):
            for j in range(n):
                s = 0.0
                for e in range(nnz):
                    s += c_weight[i, e] * site_jac[c_index[i, e], a, j]
                cj[a, j] = s
        px, py, pz = p[i, 0], p[i, 1], p[i, 2]
        for a in range(3):
            row = 3 * i + a
            r0, r1, r2 = rot[a, 0], rot[a, 1], rot[a, 2]
            for j in range(n):
                jac[row, j] = r0 * cj[0, j] + r1 * cj[1, j] + r2 * cj[2, j]
            jac[row, n + 3] = r2 * py - r1 * pz
            jac[row, n + 4] = r0 * pz - r2 * px
            jac[row, n + 5] = r1 * px - r0 * py
    jinv = se3_right_jacobian_inverse_series(xi)
    base = 3 * npt + n
    for u in range(6):
        row = base + u
        for a in range(3):  # jinv[:, :3] R^T
            jac[row, n + a] = pose_scale[u] * (jinv[u, 0] * rot[a, 0] + jinv[u, 1] * rot[a, 1] + jinv[u, 2] * rot[a, 2])
            jac[row, n + 3 + a] = pose_scale[u] * jinv[u, 3 + a]
    m, dim = jac.shape
    hess[:, :] = 0.0
    grad[:] = 0.0
    for row in range(m):  # row by row (J is row-major), skipping the many zeros (joint rows have one entry)
        for u in range(dim):
            ju = jac[row, u]
            if ju == 0.0:
                continue
            grad[u] += ju * r[row]
            for v in range(u, dim):
                hess[u, v] += ju * jac[row, v]
    for u in range(dim):
        for v in range(u + 1, dim):
            hess[v, u] = hess[u, v]


@njit(cache=True)
def damp(hess, mu, q, lower, upper, damped, box_lo, box_hi, step) -> None:
    """The LM system: damped = hess + mu diag(hess) + 1e-9 I (hess is always J^T J at the accepted point), joint
    bounds relative to q, a zero start for the QP."""
    dim = hess.shape[0]
    for u in range(dim):
        for v in range(dim):
            damped[u, v] = hess[u, v]
        damped[u, u] += mu * hess[u, u] + 1e-9
        step[u] = 0.0
    for j in range(q.shape[0]):
        box_lo[j] = lower[j] - q[j]
        box_hi[j] = upper[j] - q[j]


@njit(cache=True)
def take_step(q, trans, step, lower, upper, q_new, trans_new) -> None:
    """q_new = clip(q + dq), t_new = t + dt (the rotation part goes through mju_quatIntegrate)."""
    n = q.shape[0]
    for j in range(n):
        q_new[j] = min(max(q[j] + step[j], lower[j]), upper[j])
    for a in range(3):
        trans_new[a] = trans[a] + step[n + a]
