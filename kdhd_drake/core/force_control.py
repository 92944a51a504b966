"""Force where impedance alone cannot: the generalised-momentum observer of the external joint
torque (De Luca and Mattone 2005; Haddadin, De Luca and Albu-Schaeffer 2017), its wrench at the
tool, and force tracking on top of the impedance: an outer loop that moves the impedance's
reference along a chosen direction from the force error (Seraji and Colbaugh 1997), with a PI whose
integral may be of fractional order lambda in (0, 1]. Pure NumPy.

Conventions: M q_ddot + C q_dot + g = tau + tau_ext (robotics' g, Drake's tau_g = -g); the
generalised momentum p = M q_dot obeys p_dot = tau + tau_ext - beta, beta = g - C^T q_dot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .checks import check_positive
from .errors import ConfigError
from .fractional import grunwald_weights


def observer_beta(g, Mdot_qdot, C_qdot) -> np.ndarray:
    """beta = g - C^T q_dot, C^T q_dot = M_dot q_dot - C q_dot (M_dot = C + C^T)  # the momentum's drift"""
    return np.asarray(g) - (np.asarray(Mdot_qdot) - np.asarray(C_qdot))


def momentum_observer_step(S, p, p0, tau, beta, K_O: float, Ts: float):
    """(r_k, S_(k+1)): r_k = K_O (p_k - p_0 - S_k), S_(k+1) = S_k + Ts (tau_k - beta_k + r_k)  # the momentum observer
    (r -> tau_ext as 1 - e^(-K_O t): r_dot = K_O (tau_ext - r))."""
    r = K_O * (np.asarray(p) - np.asarray(p0) - np.asarray(S))
    return r, np.asarray(S) + Ts * (np.asarray(tau) - np.asarray(beta) + r)


def external_wrench(J, M, tau_ext, damping: float = 0.0) -> np.ndarray:
    """F = Jbar^T tau_ext = (J M^-1 J^T + damping^2 I)^-1 J M^-1 tau_ext: the wrench at the tool
    (task coordinates) whose joint torque J^T F is tau_ext's task part (dynamically consistent;
    damped near a singularity)."""
    J = np.asarray(J, dtype=float)
    MiJt = np.linalg.solve(np.asarray(M, dtype=float), J.T)
    A = J @ MiJt + damping**2 * np.eye(J.shape[0])
    return np.linalg.solve(A, MiJt.T @ np.asarray(tau_ext, dtype=float))


def fractional_integral_weights(lam: float, n: int) -> np.ndarray:
    """Grünwald–Letnikov weights of order -lambda (an integral of order lambda): w_0 = 1,
    w_j = (1 - (1 - lambda)/j) w_(j-1) = Gamma(j + lambda)/(Gamma(lambda) Gamma(j + 1))
    (eq. 3 with alpha = -lambda, :func:`~kdhd_drake.core.fractional.grunwald_weights`; lambda = 1:
    all ones, the rectangle rule)."""
    return grunwald_weights(-lam, n)


def fractional_integral_of_step(lam: float, t: float) -> float:
    """I^lambda of a unit step at t >= 0: t^lambda / Gamma(1 + lambda) (the closed form the GL sum approaches)."""
    return t**lam / math.gamma(1.0 + lam)


@dataclass
class ForceLoop:
    """The force-tracking outer loop along one direction, sampled every ``Ts``.

    Each sample, from the force F_k the robot applies along the direction (measured) and the
    setpoint F_d: e_k = F_d - F_k, and the reference's offset along the direction

        u_k = kp e_k + ki I^lambda(e)_k,  I^lambda(e)_k = Ts^lambda sum_j w_j e_(k-j)  (GL, order -lambda)

    taken as Delta_k = u_k limited to |Delta_k - Delta_(k-1)| <= max_speed Ts and |Delta_k| <=
    max_offset. Anti-windup: while the limit holds Delta back in the error's direction, the
    integral's value holds (:meth:`held_sample`: for lambda = 1 the sample's error enters as 0).
    Contact lost (F = 0): the reference moves toward the surface at max_speed at most, never faster.
    """

    setpoint: float
    kp: float
    ki: float
    lam: float
    Ts: float
    max_speed: float
    max_offset: float
    memory: int
    offset: float = 0.0
    history: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the errors kept, newest first (an array: Drake's state copies it each sample)

    def __post_init__(self):
        if not 0.0 < self.lam <= 1.0:
            raise ConfigError("force.order", self.lam, "an integral order lambda in (0, 1]")
        for name in ("kp", "ki"):
            check_positive(getattr(self, name), f"force.{name}", allow_zero=True)
        check_positive(self.max_speed, "force.max_speed")
        check_positive(self.max_offset, "force.max_offset")
        if not (isinstance(self.memory, int) and self.memory >= 1):
            raise ConfigError("force.memory", self.memory, "a whole number of samples >= 1")
        self._w = fractional_integral_weights(self.lam, self.memory - 1)

    def integral(self, history) -> float:
        """Ts^lambda sum_j w_j e_(k-j) over the kept history (newest first)."""
        h = np.asarray(history[: self.memory], dtype=float)
        return float(self.Ts**self.lam * (self._w[: len(h)] @ h))

    def held_sample(self, history) -> float:
        """The newest sample of the integral's history that holds its value: Ts^lambda (w_0 x +
        sum_(j >= 1) w_j e_(k-j)) = I_(k-1)  # anti-windup of a rate-limited GL integral

        Conditional integration for the fractional integral: at lambda = 1 the sample is 0 (the
        integral stops, the usual rule); at lambda < 1 a 0 is not enough, since the GL sum of the
        samples already kept still moves from sample to sample (its weights decay), so that while
        the limiter holds, the integral forgets and the output cycles in and out of the limit."""
        before = self.integral(history[1:])
        # (the same weights over the same samples as before's at lambda = 1, where w_j = 1: x = 0 exactly)
        rest = float(self.Ts**self.lam * (self._w[1:len(history[: self.memory])] @ np.asarray(history[1: self.memory], dtype=float)))
        return (before - rest) / (self.Ts**self.lam * self._w[0])

    def step(self, force: float) -> float:
        """The offset Delta_k for the measured force ``force`` (the loop's state moves on)."""
        e = self.setpoint - force
        history = np.concatenate(([e], self.history))
        u = self.kp * e + self.ki * self.integral(history)
        step = self.max_speed * self.Ts
        delta = min(max(u, self.offset - step), self.offset + step)
        delta = min(max(delta, -self.max_offset), self.max_offset)
        if delta != u and (u - delta) * e > 0 and self.ki > 0:  # held back in the error's direction: the integral holds
            history[0] = self.held_sample(history)
        self.history = history[: self.memory]
        self.offset = delta
        return delta
