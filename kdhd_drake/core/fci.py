"""Franka's FCI rules for a torque command, as pure functions (no Drake, no libfranka): what the
robot aborts a motion for, and libfranka's ``limitRate`` that keeps a command inside them.

Read from libfranka 0.21.3 (``include/franka/rate_limiting.h``: kMaxTorqueRate = 1000 - kLimitEps
N m/s, kLimitEps = 1e-3, kDeltaT = 1e-3 s; ``src/rate_limiting.cpp``: limitRate) and from franka-sim
1.1.7 (``franka_sim/limits/tables.py`` and ``checker.py``, which check the same rules against the
robot's error names; ``comm_constraints.py`` for the lost cycles). Per cycle, in this order:

* ``tau_J_range_violation``: a commanded |tau_J_d,i| above the joint's torque limit (87 N m for
  joints 1-4, 12 N m for 5-7: the model's effort limits), checked before the rate;
* ``controller_torque_discontinuity``: |tau_J_d,i - its previous| / (cycles x 1 ms) above
  1000 N m/s (the command without gravity: the robot adds it);
* ``joint_velocity_violation``: a measured |dq_i| more than 0.1 rad/s beyond the joint's velocity
  limit (franka-sim's margin on the safety controller; its FR3 limit is position based, ours the
  model's constant one);
* ``communication_constraints_violation``: 20 cycles in a row without a command
  (:class:`~kdhd_drake.app.bus.driver_state.DriverState`)."""

from __future__ import annotations

import numpy as np

DELTA_T = 1e-3  # s: the FCI's cycle (libfranka's kDeltaT)
LIMIT_EPS = 1e-3  # libfranka's kLimitEps: its limiter's targets lie this far inside the robot's limits
MAX_TORQUE_RATE = 1000.0  # N m/s per joint: the robot's threshold (controller_torque_discontinuity)
MEASURED_JOINT_VELOCITY_MARGIN = 0.1  # rad/s: franka-sim's allowance on the measured joint velocity
MAX_CONSECUTIVE_LOST_CYCLES = 20  # the FCI's communication_constraints_violation

TORQUE_RANGE = "tau_J_range_violation"
TORQUE_DISCONTINUITY = "controller_torque_discontinuity"
JOINT_VELOCITY = "joint_velocity_violation"


def limit_rate(tau_commanded, tau_last, max_rate: float = MAX_TORQUE_RATE - LIMIT_EPS, dt: float = DELTA_T,
               out: np.ndarray | None = None) -> np.ndarray:
    """libfranka's ``limitRate`` for torques, in its own arithmetic: each joint's rate of change from
    ``tau_last`` (the robot's last command, ``tau_J_d``), (tau - tau_last) / dt, clamped to
    +-``max_rate``, times dt, added to ``tau_last``; into ``out`` (float64, not an input) if given.
    A command not finite is refused, as libfranka refuses it."""
    tau_last = np.asarray(tau_last, dtype=float)
    if not np.all(np.isfinite(tau_commanded)):
        raise ValueError(f"a torque command not finite: {np.asarray(tau_commanded).tolist()} (libfranka refuses it)")
    out = np.empty(tau_last.shape) if out is None else out
    np.subtract(tau_commanded, tau_last, out=out)
    np.divide(out, dt, out=out)
    np.clip(out, -max_rate, max_rate, out=out)
    np.multiply(out, dt, out=out)
    return np.add(tau_last, out, out=out)


def torque_command_violation(tau, tau_last, torque_limits, cycles: int = 1, dt: float = DELTA_T,
                             max_rate: float = MAX_TORQUE_RATE) -> str | None:
    """The reflex a torque command ``tau`` (without gravity) trips after ``tau_last`` (None: the
    first of a motion, no rate), ``cycles`` cycles apart: its name and the joint's numbers, as
    franka-sim logs them, or None."""
    tau = np.asarray(tau, dtype=float)
    limits = np.asarray(torque_limits, dtype=float)
    over = np.flatnonzero(np.abs(tau) > limits)
    if over.size:
        i = int(over[0])
        return f"{TORQUE_RANGE}: tau_J_d joint {i + 1} = {tau[i]:.3f} Nm, limit {limits[i]:g} Nm"
    if tau_last is None:
        return None
    rate = (tau - np.asarray(tau_last, dtype=float)) / (max(int(cycles), 1) * dt)
    fast = np.flatnonzero(np.abs(rate) > max_rate)
    if fast.size:
        i = int(fast[0])
        return f"{TORQUE_DISCONTINUITY}: tau_J_d joint {i + 1} = {rate[i]:.3f} Nm/s, limit {max_rate:g} Nm/s"
    return None


def joint_velocity_violation(dq, velocity_limits, margin: float = MEASURED_JOINT_VELOCITY_MARGIN) -> str | None:
    """The safety controller's reflex for a measured joint velocity ``dq`` beyond its limit plus
    ``margin`` (rad/s), or None."""
    dq = np.asarray(dq, dtype=float)
    limits = np.asarray(velocity_limits, dtype=float)
    over = np.flatnonzero(np.abs(dq) > limits + margin)
    if over.size:
        i = int(over[0])
        return f"{JOINT_VELOCITY}: dq joint {i + 1} = {dq[i]:.3f} rad/s, limit {limits[i]:g} rad/s"
    return None
