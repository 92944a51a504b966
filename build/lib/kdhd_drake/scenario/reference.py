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


def reference_trajectory(cfg, num_x: int = 3) -> PiecewisePolynomial:
    """The PiecewisePolynomial of a TrajectoryConfig with ``num_x`` external coordinates."""
    start = np.asarray(cfg.start_W, dtype=float)
    if start.shape != (num_x,):
        raise ConfigError("trajectory.start_W", cfg.start_W,
                          f"{num_x} coordinates (x, y, z [m]{', yaw [rad]' if num_x == 4 else ''})")
    if cfg.kind == "trapezoid":
        return trapezoid_reference(start, cfg.displacement_W, cfg.t_ramp, cfg.t_stop)
    if cfg.kind == "constant":
        return PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.column_stack([start, start]))
    if cfg.kind == "piecewise_linear":
        times = np.asarray(cfg.times, dtype=float)
        pts = np.asarray(cfg.positions_W, dtype=float)
        if times.ndim != 1 or len(times) < 2 or times[0] != 0 or np.any(np.diff(times) <= 0):
            raise ConfigError("trajectory.times", cfg.times, "two or more increasing times starting at 0 [s]")
        if pts.shape != (len(times), num_x):
            raise ConfigError("trajectory.positions_W", cfg.positions_W, f"{len(times)} points of {num_x} coordinates")
        return PiecewisePolynomial.FirstOrderHold(times, pts.T)
    raise ConfigError("trajectory.kind", cfg.kind, f"one of {TRAJECTORY_KINDS}")
