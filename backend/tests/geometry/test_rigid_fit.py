import numpy as np

from vrdagger.geometry.lie import so3_exp
from vrdagger.geometry.rigid_fit import kabsch


def test_kabsch_recovers_a_rigid_transform_and_never_reflects():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(12, 3))
    rot, trans = so3_exp(np.array([0.4, -1.1, 2.0])), np.array([0.3, -0.2, 1.0])
    r, t = kabsch(points, points @ rot.T + trans)
    assert np.allclose(r, rot, atol=1e-12) and np.allclose(t, trans, atol=1e-12)
    mirrored = points * np.array([1.0, 1.0, -1.0])
    r, _ = kabsch(points, mirrored)
    assert np.isclose(np.linalg.det(r), 1.0)


def test_kabsch_weights_select_the_points_that_count():
    rng = np.random.default_rng(1)
    points = rng.normal(size=(6, 3))
    target = points + np.array([0.1, 0.0, 0.0])
    target[5] += 10.0  # an outlier with zero weight changes nothing
    r, t = kabsch(points, target, weights=np.array([1.0, 1, 1, 1, 1, 0]))
    assert np.allclose(r, np.eye(3), atol=1e-12) and np.allclose(t, [0.1, 0, 0], atol=1e-12)
