import numpy as np
import pytest

from vrdagger.geometry import lie
from vrdagger.geometry.rotations import (
    IDENTITY_R6,
    axis_angle_to_mat,
    gram_schmidt,
    mat_to_quat,
    mat_to_r6,
    mat_to_rotvec,
    quat_mul,
    quat_to_mat,
    r6_degenerate,
    r6_to_mat,
    rotvec_to_mat,
)


def test_round_trips():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    r = quat_to_mat(q)
    assert np.allclose(r6_to_mat(mat_to_r6(r)), r, atol=1e-12)
    q2 = mat_to_quat(r)
    assert np.allclose(np.abs(np.sum(q2 * q, axis=1)), 1.0, atol=1e-12)
    v = rng.normal(size=(50, 3))
    v = v / np.linalg.norm(v, axis=1, keepdims=True) * rng.uniform(0, 3, (50, 1))
    assert np.allclose(mat_to_rotvec(rotvec_to_mat(v)), v, atol=1e-9)
    assert np.allclose(axis_angle_to_mat([0, 0, 1], np.pi / 2) @ [1, 0, 0], [0, 1, 0])


def test_gram_schmidt_of_unnormalised_input_is_a_rotation():
    r = r6_to_mat(np.array([2.0, 0.1, 0, 0.3, 3.0, 0.2]))
    assert np.allclose(r.T @ r, np.eye(3)) and np.isclose(np.linalg.det(r), 1)


def test_degenerate_6d_is_rejected():
    with pytest.raises(ValueError, match="degenerate"):
        r6_to_mat(np.array([1.0, 0, 0, 2.0, 0, 0]))


def test_scalar_gram_schmidt_is_the_batched_chart_on_one_vector():
    rng = np.random.default_rng(1)
    r6 = rng.normal(size=(20, 6))
    assert np.allclose(np.stack([gram_schmidt(v) for v in r6]), r6_to_mat(r6), atol=1e-14)
    assert np.array_equal(r6_to_mat(IDENTITY_R6), np.eye(3))


def test_degenerate_6d_is_flagged_per_row():
    r6 = np.array([IDENTITY_R6, [0.0, 0, 0, 0, 1, 0], [1.0, 2, 3, 2, 4, 6]])
    assert r6_degenerate(r6).tolist() == [False, True, True]
    with pytest.raises(ValueError, match="degenerate"):
        r6_to_mat(r6)


def test_quaternion_product_composes_rotations():
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(2, 10, 4))
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    assert np.allclose(quat_to_mat(quat_mul(a, b)), quat_to_mat(a) @ quat_to_mat(b), atol=1e-12)


def test_rotation_vectors_are_the_lie_maps_batched():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(4, 5, 3))
    r = rotvec_to_mat(v)
    assert r.shape == (4, 5, 3, 3) and mat_to_rotvec(r).shape == (4, 5, 3)
    assert np.array_equal(r[2, 3], lie.so3_exp(v[2, 3]))
    assert np.array_equal(mat_to_rotvec(r)[1, 4], lie.so3_log(r[1, 4]))
    assert np.allclose(axis_angle_to_mat(v, 0.5), rotvec_to_mat(v / np.linalg.norm(v, axis=-1, keepdims=True) * 0.5))
    assert np.allclose(axis_angle_to_mat([0.0, 0.0, 2.0], np.array([0.0, np.pi])), [np.eye(3), np.diag([-1, -1, 1.0])])


def test_bad_shapes_and_a_zero_axis_are_rejected():
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        rotvec_to_mat(np.zeros(6))
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\)"):
        mat_to_rotvec(np.eye(4))
    with pytest.raises(ValueError, match="axis is zero"):
        axis_angle_to_mat(np.zeros(3), 1.0)
