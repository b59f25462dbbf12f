"""SO(3)/SE(3) maps: group axioms, exp/log round trips, Jacobians against finite differences."""

import numpy as np
import pytest

from vrdagger.geometry import lie


def _random_rotvecs(rng, n, max_angle=np.pi):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True) * rng.uniform(0, max_angle, (n, 1))


def test_hat_is_the_cross_product_and_broadcasts():
    rng = np.random.default_rng(0)
    w, v = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    k = lie.hat(w)
    assert k.shape == (7, 3, 3)
    assert np.allclose(np.einsum("kij,kj->ki", k, v), np.cross(w, v))
    assert np.allclose(k, -np.swapaxes(k, 1, 2))
    assert np.allclose(lie.hat(w[0]), k[0])


def test_so3_exp_is_a_one_parameter_subgroup_of_rotations():
    rng = np.random.default_rng(1)
    for w in _random_rotvecs(rng, 20, 3.0):
        r = lie.so3_exp(w)
        assert np.allclose(r.T @ r, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(r), 1.0)
        assert np.allclose(lie.so3_exp(-w), r.T, atol=1e-12)  # inverse
        assert np.allclose(lie.so3_exp(0.3 * w) @ lie.so3_exp(0.7 * w), r, atol=1e-12)  # exp(aw) exp(bw)
        assert np.allclose(r @ w, w, atol=1e-12)  # the axis is fixed
    assert np.array_equal(lie.so3_exp(np.zeros(3)), np.eye(3))


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 1e-3, 1.0, 3.0, np.pi - 1e-3, np.pi - 1e-5, np.pi - 1e-9])
def test_so3_log_inverts_exp_from_zero_to_pi(angle):
    rng = np.random.default_rng(2)
    for axis in rng.normal(size=(10, 3)):
        w = axis / np.linalg.norm(axis) * angle
        assert np.allclose(lie.so3_log(lie.so3_exp(w)), w, atol=1e-9), (angle, w)


def test_so3_log_at_pi_returns_an_angle_of_pi_about_the_axis():
    w = np.array([0.0, 0.6, 0.8]) * np.pi
    out = lie.so3_log(lie.so3_exp(w))
    assert np.isclose(np.linalg.norm(out), np.pi) and np.allclose(np.abs(out), np.abs(w), atol=1e-9)


def test_the_row_kernels_equal_the_single_maps():
    rng = np.random.default_rng(3)
    w = _random_rotvecs(rng, 30)
    r = lie.so3_exp_many(w)
    assert np.array_equal(r, np.stack([lie.so3_exp(x) for x in w]))
    assert np.array_equal(lie.so3_log_many(r), np.stack([lie.so3_log(x) for x in r]))


def test_so3_left_jacobian_against_finite_differences_and_its_inverse():
    """exp(w + d) ~= exp(J_l(w) d) exp(w)."""
    rng = np.random.default_rng(4)
    for w in [*_random_rotvecs(rng, 5, 2.5), np.zeros(3), np.full(3, 1e-7)]:
        jl = lie.so3_left_jacobian(w)
        fd = np.zeros((3, 3))
        for i in range(3):
            d = np.zeros(3)
            d[i] = 1e-6
            fd[:, i] = (
                lie.so3_log(lie.so3_exp(w + d) @ lie.so3_exp(w).T) - lie.so3_log(lie.so3_exp(w - d) @ lie.so3_exp(w).T)
            ) / 2e-6
        assert np.allclose(jl, fd, atol=1e-7)
        assert np.allclose(lie.so3_left_jacobian_inverse(w) @ jl, np.eye(3), atol=1e-10)


def test_lie_closed_forms_against_finite_differences():
    rng = np.random.default_rng(2)
    for _ in range(5):
        xi = rng.normal(size=6) * 0.4
        r, t = lie.se3_exp(xi)
        assert np.allclose(lie.se3_log(r, t), xi, atol=1e-9)
        exact = lie.se3_right_jacobian_inverse(xi)
        fd = np.zeros((6, 6))
        for i in range(6):
            d = np.zeros(6)
            d[i] = 1e-6
            rp, tp = lie.se3_exp(d)
            rm, tm = lie.se3_exp(-d)
            fd[:, i] = (lie.se3_log(r @ rp, r @ tp + t) - lie.se3_log(r @ rm, r @ tm + t)) / 2e-6
        assert np.allclose(exact, fd, atol=1e-6)
        small = xi * 0.1  # the solver's series form, for one frame's increment
        assert np.allclose(
            lie.se3_right_jacobian_inverse_series(small), lie.se3_right_jacobian_inverse(small), atol=1e-4
        )


def test_se3_exp_and_log_are_inverse_through_zero():
    for xi in (np.zeros(6), np.array([0.1, -0.2, 0.3, 1e-10, 0.0, -1e-10]), np.array([0.5, 0, 0, 0, 0, 2.0])):
        r, t = lie.se3_exp(xi)
        assert np.allclose(lie.se3_log(r, t), xi, atol=1e-12)
    r, t = lie.se3_exp(np.array([0.1, 0.2, 0.3, 0.0, 0.0, 0.0]))
    assert np.array_equal(r, np.eye(3)) and np.allclose(t, [0.1, 0.2, 0.3])


def test_se3_adjoint_algebra_is_the_lie_bracket():
    """ad(xi) eta is the se(3) bracket of the 4x4 matrix forms: [X, E] = X E - E X."""
    rng = np.random.default_rng(5)

    def wedge(v):
        m = np.zeros((4, 4))
        m[:3, :3], m[:3, 3] = lie.hat(v[3:]), v[:3]
        return m

    xi, eta = rng.normal(size=6), rng.normal(size=6)
    bracket = wedge(xi) @ wedge(eta) - wedge(eta) @ wedge(xi)
    out = lie.se3_adjoint_algebra(xi) @ eta
    assert np.allclose(wedge(out), bracket)
