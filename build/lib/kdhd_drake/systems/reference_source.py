"""A reference source for the sampled controller: x_d(t_k) held from just before each sample."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

# Each held value starts this fraction of Ts before the controller's update reads it, so that the
# update's time (computed by the simulator as offset + j period) is never an ulp short of the break.
_MARGIN = 1e-6


def sampled_reference(trajectory, Ts: float, end_time: float, sample_lead: float = 0.0) -> PiecewisePolynomial:
    """A zero-order hold of ``trajectory`` at t_k = k Ts whose value x_d(t_k) starts at
    t_k - sample_lead (a little before), for k = 0 .. end_time/Ts + 2; the last value holds after."""
    N = int(math.ceil(end_time / Ts - 1e-9)) + 3
    t = np.arange(N) * Ts
    values = np.column_stack([trajectory.value(tk).ravel() for tk in t])
    breaks = np.concatenate([[0.0], t[1:] - sample_lead - _MARGIN * Ts, [t[-1] + Ts]])
    return PiecewisePolynomial.ZeroOrderHold(breaks, np.column_stack([values, values[:, -1]]))


def sampled_reference_source(trajectory, Ts: float, end_time: float, sample_lead: float = 0.0) -> TrajectorySource:
    """A TrajectorySource of :func:`sampled_reference`, for an ImpedanceController's ``x_desired``
    (or ``x_desired_dot``, from ``trajectory.derivative(1)``) input. Evaluated in C++."""
    return TrajectorySource(sampled_reference(trajectory, Ts, end_time, sample_lead), output_derivative_order=0,
                            zero_derivatives_beyond_limits=True)
