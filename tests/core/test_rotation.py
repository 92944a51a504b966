"""Rotations and the orientation error of a pose impedance, against SciPy's rotations (another
library) and closed forms: axis-angle round trips, the two error forms, continuity and the branch cut."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kdhd_drake.core.rotation import (
    axis_angle_to_matrix,
    matrix_to_quat,
    orientation_error,
    quat_log,
    quat_to_matrix,
    rpy_to_matrix,
)
from kdhd_drake.core.task_space import TaskSpace

RNG = np.random.default_rng(11)


def _unit(v):
    return v / np.linalg.norm(v)


def _wxyz(R):
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def test_conversions_agree_with_scipy():
    for _ in range(50):
        r = Rotation.random(random_state=RNG.integers(1 << 30))
        R = r.as_matrix()
        q = matrix_to_quat(R)
        assert q[0] >= 0
        np.testing.assert_allclose(quat_to_matrix(q), R, atol=1e-14)
        np.testing.assert_allclose(abs(q @ _wxyz(R)), 1.0, atol=1e-14)  # the same rotation, either sign
        rv = r.as_rotvec()
        np.testing.assert_allclose(axis_angle_to_matrix(rv), R, atol=1e-13)
        np.testing.assert_allclose(quat_log(q), rv, atol=1e-12)
    rpy = [0.3, -0.7, 2.1]
    np.testing.assert_allclose(rpy_to_matrix(rpy), Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-15)


@pytest.mark.parametrize("theta", [1e-9, 1e-4, 0.1, 0.5, 1.5, 3.0, math.pi - 1e-6])
def test_error_of_a_known_rotation_is_its_axis_angle(theta):
    # R_d = exp(theta k) R: the rotation vector error is theta k (W frame), the quaternion error sin(theta/2) k.
    for _ in range(5):
        k = _unit(RNG.normal(size=3))
        R = Rotation.random(random_state=RNG.integers(1 << 30)).as_matrix()
        R_d = axis_angle_to_matrix(theta * k) @ R
        q, q_d = matrix_to_quat(R), matrix_to_quat(R_d)
        np.testing.assert_allclose(orientation_error(q_d, q, "rotation_vector"), theta * k, atol=1e-9 * max(1, theta))
        np.testing.assert_allclose(orientation_error(q_d, q, "quaternion"), math.sin(theta / 2) * k, atol=1e-12)
        # Either quaternion sign of either orientation gives the same error.
        np.testing.assert_allclose(orientation_error(-q_d, q), orientation_error(q_d, -q), atol=1e-12)


def test_error_is_continuous_below_pi_and_flips_at_the_branch_cut():
    k = _unit(np.array([0.2, -0.5, 0.8]))
    angles = np.linspace(0.0, 2 * math.pi, 4001)
    errors = np.array([orientation_error(matrix_to_quat(axis_angle_to_matrix(a * k)), [1.0, 0, 0, 0]) for a in angles])
    steps = np.linalg.norm(np.diff(errors, axis=0), axis=1)
    below = angles[1:] < math.pi - 1e-3
    assert np.max(steps[below]) < 2.0 * (angles[1] - angles[0])  # continuous, of slope 1
    assert np.max(np.linalg.norm(errors, axis=1)) <= math.pi + 1e-12  # the shortest rotation
    # Across pi the error jumps from +pi k to -pi k: the rotation the other way round is shorter.
    i = np.searchsorted(angles, math.pi)
    np.testing.assert_allclose(errors[i - 1], (angles[i - 1]) * k, atol=1e-9)
    np.testing.assert_allclose(errors[i + 1], (angles[i + 1] - 2 * math.pi) * k, atol=1e-9)


def test_pose_task_space_orders_rotation_first_like_drake():
    task = TaskSpace("pose")
    assert task.selection == (0, 1, 2, 3, 4, 5) and task.error_components == ("rx", "ry", "rz", "x", "y", "z")
    x = np.concatenate([matrix_to_quat(np.eye(3)), [0.1, 0.2, 0.3]])
    x_d = np.concatenate([matrix_to_quat(axis_angle_to_matrix([0, 0, 0.4])), [0.1, 0.25, 0.3]])
    np.testing.assert_allclose(task.error(x_d, x), [0, 0, 0.4, 0, 0.05, 0], atol=1e-15)
    np.testing.assert_allclose(task.generalized_force([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]), [4, 5, 6, 1, 2, 3])
    scara = TaskSpace("schoenflies")
    np.testing.assert_allclose(scara.generalized_force([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]), [1, 2, 3, 6])


@pytest.mark.parametrize("name, x_d, x, expected", [
    ("translation", [0.1, 0.2, 0.3], [0.0, 0.25, 0.3], [0.1, -0.05, 0.0]),
    ("schoenflies", [0.0, 0.0, 0.1, 3.0], [0.0, 0.0, 0.0, -3.0], [0.0, 0.0, 0.1, 6.0 - 2 * math.pi]),  # yaw wrapped
    ("pose", [1.0, 0.0, 0.0, 0.0, 0.1, 0.2, 0.3], [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0, 0, 0, 0.1, 0.2, 0.3]),
])
def test_error_takes_plain_lists_in_every_task_space(name, x_d, x, expected):
    task = TaskSpace(name)
    e = task.error(x_d, x)
    assert isinstance(e, np.ndarray) and e.shape == (task.num_e,)
    np.testing.assert_allclose(e, expected, atol=1e-15)


def test_rotation_angle_is_the_angle_of_an_axis_angle_rotation_down_to_tiny_angles():
    """rotation_angle(R) of R = exp(theta k) (Rodrigues, core.rotation.axis_angle_to_matrix) is
    theta, from 1e-9 rad (where acos of the trace would give 0 or 2e-8) to pi - 1e-3."""
    from kdhd_drake.core.rotation import axis_angle_to_matrix, rotation_angle

    k = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    for theta in (1e-9, 1e-5, 0.3, 1.5, np.pi - 1e-3):
        assert rotation_angle(axis_angle_to_matrix(theta * k)) == pytest.approx(theta, rel=1e-9)
