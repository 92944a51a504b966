"""Reference trajectories x_d(t) of the platform origin (W frame, m), on Drake's PiecewisePolynomial."""

from __future__ import annotations

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from ..core.errors import ConfigError
from .schema import TRAJECTORY_KINDS


def trapezoid_reference(start_W, displacement_W=(0.1, 0.1, 0.1), t_ramp=0.5, t_stop=3.0) -> PiecewisePolynomial:
    """Case study A (Section 5.2): constant velocity from start to start + displacement in t_ramp,
    hold t_stop, back in t_ramp, hold t_stop."""
    if not t_ramp > 0:
        raise ConfigError("trajectory.t_ramp", t_ramp, "a ramp time in seconds > 0")
    if not t_stop >= 0:
        raise ConfigError("trajectory.t_stop", t_stop, "a stop time in seconds >= 0")
    a = np.asarray(start_W, dtype=float)
    d = np.asarray(displacement_W, dtype=float)
    if d.shape != a.shape:
        raise ConfigError("trajectory.displacement_W", list(d), f"{len(a)} coordinates, like start_W")
    b = a + d
    times = [0.0, t_ramp, t_ramp + t_stop, 2 * t_ramp + t_stop, 2 * t_ramp + 2 * t_stop]
    return PiecewisePolynomial.FirstOrderHold(times, np.column_stack([a, b, b, a, a]))


def _positions(cfg, n: int) -> PiecewisePolynomial:
    """The position part of a TrajectoryConfig: ``n`` coordinates (3, or 4 with a yaw)."""
    start = np.asarray(cfg.start_W, dtype=float)
    if start.shape != (n,):
        raise ConfigError("trajectory.start_W", cfg.start_W, f"{n} coordinates (x, y, z [m]{', yaw [rad]' if n == 4 else ''})")
    if cfg.kind == "trapezoid":
        return trapezoid_reference(start, cfg.displacement_W, cfg.t_ramp, cfg.t_stop)
    if cfg.kind == "constant":
        return PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.column_stack([start, start]))
    if cfg.kind == "piecewise_linear":
        times = np.asarray(cfg.times, dtype=float)
        pts = np.asarray(cfg.positions_W, dtype=float)
        if times.ndim != 1 or len(times) < 2 or times[0] != 0 or np.any(np.diff(times) <= 0):
            raise ConfigError("trajectory.times", cfg.times, "two or more increasing times starting at 0 [s]")
        if pts.shape != (len(times), n):
            raise ConfigError("trajectory.positions_W", cfg.positions_W, f"{len(times)} points of {n} coordinates")
        return PiecewisePolynomial.FirstOrderHold(times, pts.T)
    raise ConfigError("trajectory.kind", cfg.kind, f"one of {TRAJECTORY_KINDS}")


def _rpy(values, key):
    v = np.asarray(values, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ConfigError(key, list(values), "roll, pitch, yaw [deg]")
    return np.radians(v)


def orientation_slerp(cfg):
    """The reference's orientation: Drake's PiecewiseQuaternionSlerp between the key orientations
    (roll-pitch-yaw of the tool frame in W), at the same times as the positions."""
    from pydrake.math import RollPitchYaw, RotationMatrix
    from pydrake.trajectories import PiecewiseQuaternionSlerp

    start = _rpy(cfg.start_rpy_deg, "trajectory.start_rpy_deg")
    if cfg.kind == "trapezoid":
        far = start + _rpy(cfg.displacement_rpy_deg, "trajectory.displacement_rpy_deg")
        times = [0.0, cfg.t_ramp, cfg.t_ramp + cfg.t_stop, 2 * cfg.t_ramp + cfg.t_stop, 2 * cfg.t_ramp + 2 * cfg.t_stop]
        keys = [start, far, far, start, start]
    elif cfg.kind == "piecewise_linear" and cfg.rpy_deg:
        if len(cfg.rpy_deg) != len(cfg.times):
            raise ConfigError("trajectory.rpy_deg", cfg.rpy_deg, f"{len(cfg.times)} orientations, one per time (or none)")
        times, keys = list(cfg.times), [_rpy(r, f"trajectory.rpy_deg[{i}]") for i, r in enumerate(cfg.rpy_deg)]
    else:
        times, keys = [0.0, 1.0], [start, start]
    return PiecewiseQuaternionSlerp(times, [RotationMatrix(RollPitchYaw(k)) for k in keys])


def _sample_times(end_time: float, Ts: float) -> np.ndarray:
    return np.arange(0.0, end_time + Ts / 2, Ts)


def reference_trajectory(cfg, task=3, end_time: float = 0.0, Ts: float = 0.005) -> PiecewisePolynomial:
    """x_d(t) of a TrajectoryConfig for a task space (a TaskSpace, or its number of coordinates, 3
    or 4), W frame. A full pose, [quaternion (w, x, y, z); p], is sampled at t_k = k Ts up to
    ``end_time`` (positions as for a translation, orientations by slerp) and held first-order
    between samples: exact where the controller samples it, and a C++ TrajectorySource."""
    n = task if isinstance(task, int) else task.pose_size
    if n != 7:
        return _positions(cfg, n)
    positions, slerp = _positions(cfg, 3), orientation_slerp(cfg)
    t = _sample_times(end_time, Ts)
    p = positions.vector_values(np.minimum(t, positions.end_time()))
    quats = np.column_stack([slerp.orientation(min(tk, slerp.end_time())).wxyz() for tk in t])
    return PiecewisePolynomial.FirstOrderHold(t, np.vstack([quats, p]))


def reference_twist(cfg, task, reference, end_time: float = 0.0, Ts: float = 0.005) -> PiecewisePolynomial:
    """The reference's twist in the task coordinates (for the measured-velocity derivative): the
    time derivative of the coordinates for a translation or Schoenflies motion (the yaw rate is
    w_z); for a full pose [w_W; v_W], w from the slerp (its angular velocity), sampled like the pose."""
    if not task.full_pose:
        return reference.derivative(1)
    positions, slerp = _positions(cfg, 3), orientation_slerp(cfg)
    velocity = positions.derivative(1)
    t = _sample_times(end_time, Ts)
    omega = np.column_stack([slerp.angular_velocity(tk) if tk < slerp.end_time() else np.zeros(3) for tk in t])
    v = np.column_stack([velocity.value(tk).ravel() if tk < positions.end_time() else np.zeros(3) for tk in t])
    return PiecewisePolynomial.ZeroOrderHold(t, np.vstack([omega, v]))
