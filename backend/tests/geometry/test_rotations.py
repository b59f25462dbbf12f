import numpy as np
import pytest

from vrdagger.geometry.rotations import (
    axis_angle_to_mat,
    mat_to_quat,
    mat_to_r6,
    mat_to_rotvec,
    quat_to_mat,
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
