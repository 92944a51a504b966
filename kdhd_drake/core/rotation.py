"""Rotations in pure NumPy: unit quaternions (w, x, y, z, Drake's order), rotation matrices, the
rotation vector (the log map of SO(3)), and the orientation errors of a pose impedance.

Conventions: a quaternion q = (w, v) rotates as R(q) v = q v q*; R_AB maps B-frame vectors to A.
The orientation error of the desired R_d from the measured R is the rotation R_d R^T, expressed in
W (the world frame), as
* ``rotation_vector``: e_R = log(R_d R^T)^v = theta k (theta in [0, pi], k the unit axis): the
  choice of the CIC, FZI and ros2_controllers Cartesian impedance controllers;
* ``quaternion``: e_R = the vector part of the quaternion of R_d R^T, sin(theta/2) k (franka_ros's
  choice): half the rotation-vector error at small angles.
Both are the shortest rotation (the quaternion taken with w >= 0): at theta = pi the direction of
the error flips (the branch cut; the impedance's restoring torque changes sign there).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError

ORIENTATION_ERRORS = ("rotation_vector", "quaternion")


def quat_multiply(a, b) -> np.ndarray:
    """a b (Hamilton product), (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def quat_conjugate(q) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_to_matrix(q) -> np.ndarray:
    """R(q) for a quaternion (normalised here)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_to_quat(R) -> np.ndarray:
    """The unit quaternion (w >= 0) of a rotation matrix (Shepperd's method: stable for any angle)."""
    R = np.asarray(R, dtype=float)
    t = np.trace(R)
    if t > max(R[0, 0], R[1, 1], R[2, 2]):
        s = math.sqrt(1.0 + t) * 2
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] >= R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def rpy_to_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (Drake's RollPitchYaw, extrinsic x-y-z), angles in rad."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def axis_angle_to_matrix(rotation_vector) -> np.ndarray:
    """exp([r]x): the rotation of |r| about r/|r| (Rodrigues)."""
    r = np.asarray(rotation_vector, dtype=float)
    theta = float(np.linalg.norm(r))
    if theta < 1e-300:
        return np.eye(3)
    k = r / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * K + (1 - math.cos(theta)) * K @ K


def quat_log(q) -> np.ndarray:
    """The rotation vector theta k of a unit quaternion, for the shortest rotation (w >= 0): theta in [0, pi]."""
    q = np.asarray(q, dtype=float)
    q = -q if q[0] < 0 else q
    v = q[1:]
    s = float(np.linalg.norm(v))
    if s < 1e-12:  # theta / sin(theta/2) -> 2 / w as theta -> 0 (second order exact)
        return 2.0 * v / q[0]
    return 2.0 * math.atan2(s, q[0]) / s * v


def orientation_error(q_d, q, kind: str = "rotation_vector") -> np.ndarray:
    """e_R, W frame: the rotation from the measured orientation q to the desired q_d, q_d q* (the
    quaternion of R_d R^T), as its rotation vector log(R_d R^T)^v or its vector part sin(theta/2) k."""
    e = quat_multiply(q_d, quat_conjugate(q))
    e = -e if e[0] < 0 else e  # the shortest rotation
    if kind == "rotation_vector":
        return quat_log(e)
    if kind == "quaternion":
        return e[1:].copy()
    raise ConfigError("orientation_error", kind, f"one of {ORIENTATION_ERRORS}")


def rotation_angle(R) -> float:
    """The angle [rad] of the rotation matrix ``R``: atan2 of its skew part's norm against
    (trace - 1) / 2, accurate near 0 (where acos of the trace is not)."""
    skew = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return math.atan2(math.sqrt(skew @ skew), (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0)


def check_rotation_matrix(R, name: str, tol: float = 1e-9) -> np.ndarray:
    """``R`` as a 3 x 3 array, or ConfigError if it is not a proper rotation (R^T R = I, det +1)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ConfigError(name, R.tolist(), "a 3 x 3 rotation matrix with finite entries")
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if err > tol or np.linalg.det(R) < 0:
        raise ConfigError(name, R.tolist(), f"a rotation matrix (R^T R = I to {tol:g}, det = +1); |R^T R - I| = {err:.3g}, "
                                            f"det = {np.linalg.det(R):.6g}")
    return R
