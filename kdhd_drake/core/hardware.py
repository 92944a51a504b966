"""Hardware imperfections of a real robot controller, as pure functions (no Drake): encoders with a
resolution, noise and a first-order filter; motors with force and slew-rate limits.

Every model is off by default (a resolution, sigma, time constant or limit of 0 means "ideal"), and
then returns its input unchanged, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError


def per_joint(values, n: int, name: str, unit: str, positive: bool = False) -> np.ndarray:
    """One non-negative finite value per joint (``positive``: > 0): ``[]`` -> zeros, a single
    value -> all joints."""
    v = np.asarray(values if values is not None else [], dtype=float).ravel()
    if v.size == 0:
        return np.zeros(n)
    if v.size == 1:
        v = np.full(n, v[0])
    if v.size != n or not np.all(np.isfinite(v)) or np.any(v < 0) or (positive and np.any(v == 0)):
        bound = "> 0 (an empty list for none)" if positive else ">= 0"
        raise ConfigError(name, np.asarray(values).tolist(), f"{n} values (or one) {bound} [{unit}], one per joint")
    return v


@dataclass(eq=False)
class EncoderModel:
    """What an encoder reports of the true joint positions q at sample k:

        q_m = r round((q + n_k) / r)   (r: resolution [m per count]; n_k ~ N(0, sigma^2), seeded)

    then, with a time constant T_f > 0, a first-order low-pass filter discretised by backward Euler,
    q_f,k = q_f,k-1 + a (q_m,k - q_f,k-1), a = Ts / (T_f + Ts), started at the first measurement.
    The noise of sample k is the k-th row of a table drawn once from the seed, so a run is the same
    whatever order it is computed in, and another seed gives another run.
    """

    resolution: np.ndarray
    sigma: np.ndarray
    filter_time_constant: float
    Ts: float
    seed: int = 0
    max_samples: int = 0

    def __post_init__(self):
        n = len(self.resolution)
        if self.filter_time_constant < 0 or not math.isfinite(self.filter_time_constant):
            raise ConfigError("sensors.filter_time_constant_s", self.filter_time_constant, "a time constant >= 0 [s]")
        self.noise = (np.random.default_rng(self.seed).standard_normal((self.max_samples, n)) * self.sigma
                      if np.any(self.sigma > 0) else None)
        self.alpha = self.Ts / (self.filter_time_constant + self.Ts) if self.filter_time_constant > 0 else 1.0

    @property
    def ideal(self) -> bool:
        return not (np.any(self.resolution > 0) or self.noise is not None or self.filter_time_constant > 0)

    def quantize(self, q) -> np.ndarray:
        """q rounded to whole counts of each joint's resolution (joints with resolution 0 untouched)."""
        r = self.resolution
        return np.where(r > 0, np.round(np.asarray(q) / np.where(r > 0, r, 1.0)) * r, q)

    def measure(self, q, k: int) -> np.ndarray:
        """The measurement of sample k (before the filter): noise, then whole counts."""
        q = np.asarray(q, dtype=float)
        if self.noise is not None:
            q = q + self.noise[min(k, len(self.noise) - 1)]
        return self.quantize(q)

    def filter(self, q_m, filtered_prev, started: bool) -> np.ndarray:
        """q_f,k = q_f,k-1 + a (q_m,k - q_f,k-1), the first sample passed through."""
        if self.alpha == 1.0 or not started:
            return q_m
        return filtered_prev + self.alpha * (q_m - filtered_prev)


def noise_effort_std(weights_per_Ts_alpha, sigma) -> float:
    """Standard deviation of a linear filter's output y_k = sum_j c_j n_{k-j} for white noise n of
    standard deviation sigma: sigma sqrt(sum_j c_j^2)  (e.g. c_j = w_j / Ts^alpha for GL)."""
    c = np.asarray(weights_per_Ts_alpha, dtype=float)
    return float(sigma * math.sqrt(float(np.sum(c**2))))


@dataclass(eq=False)
class ActuatorLimits:
    """Motor limits: |tau_i| <= force_limit_i [N] and |tau_i,k - tau_i,k-1| <= slew_i Ts [N/s x s]
    (the effort changes only at samples). Internally 0 means no limit; a scenario says "no limit"
    with an empty list (a limit of 0 is refused: it would read as "no limit")."""

    force_limit: np.ndarray
    slew_rate_limit: np.ndarray
    Ts: float

    @property
    def ideal(self) -> bool:
        return not (np.any(self.force_limit > 0) or np.any(self.slew_rate_limit > 0))

    def apply(self, tau_cmd, tau_prev) -> np.ndarray:
        """The effort the motors apply for the commanded ``tau_cmd``, after ``tau_prev``."""
        tau = np.asarray(tau_cmd, dtype=float)
        if np.any(self.slew_rate_limit > 0):
            step = np.where(self.slew_rate_limit > 0, self.slew_rate_limit * self.Ts, np.inf)
            tau = np.clip(tau, tau_prev - step, tau_prev + step)
        if np.any(self.force_limit > 0):
            lim = np.where(self.force_limit > 0, self.force_limit, np.inf)
            tau = np.clip(tau, -lim, lim)
        return tau


def encoder_model(resolution, sigma, filter_time_constant, Ts, seed, num_q, max_samples) -> EncoderModel:
    """An EncoderModel from scenario values (per-joint lists or one value), checked."""
    return EncoderModel(per_joint(resolution, num_q, "sensors.resolution", "m (rad for a revolute joint) per count"),
                        per_joint(sigma, num_q, "sensors.noise_sigma", "m (rad for a revolute joint)"), float(filter_time_constant), Ts,
                        int(seed), max_samples)


def actuator_limits(force_limit, slew_rate_limit, Ts, num_q) -> ActuatorLimits:
    return ActuatorLimits(per_joint(force_limit, num_q, "actuators.force_limit", "N (N m for a revolute joint)", positive=True),
                          per_joint(slew_rate_limit, num_q, "actuators.slew_rate_limit", "N/s (N m/s for a revolute joint)", positive=True), Ts)
