"""The range of impedances a sampled law renders passively: its Z-width (Colgate and Brown 1994),
for every law, order, discretisation, sample time and delay. Pure NumPy.

One axis of the robot, of physical damping ``b`` [N s/m], under the sampled law C(z) (force per
sampled displacement, :func:`~kdhd_drake.core.passivity.sampled_law`) held over each sample, its
force applied ``d`` samples late (a computation and communication delay of d cycles: z^-d C). By
Colgate and Schenkel's condition the pair is passive iff

    b > b(w) = T / (2 (1 - cos wT)) Re{(1 - e^(-jwT)) e^(-j d wT) C(e^(jwT))}  for 0 < w <= pi/T,

(:func:`~kdhd_drake.core.passivity.damping_needed`, with the delay). C is affine in each of K, D
and HD (KDHDc's K - H(1) HD included), so for the others fixed the passive values of one gain are
an interval, the intersection over w of one half-line each: :func:`passive_interval`. For a spring
and a damper without delay it is Colgate and Brown's b > KT/2 + |B|; with d cycles of delay on a
spring alone, b > K T (d + 1/2) (the bound at w -> 0: (cos d wT - cos (d+1) wT)/(1 - cos wT) ->
2d + 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .impedance import law_terms


def frequency_grid(Ts: float, points: int = 1500) -> np.ndarray:
    """w from 1e-5 pi/T to pi/T [rad/s]: log-spaced, with Nyquist itself (where a sampled damper
    asks its largest damping)."""
    nyquist = math.pi / Ts
    return np.unique(np.concatenate([np.logspace(math.log10(1e-5 * nyquist), math.log10(nyquist), points), [nyquist]]))


def delayed_damping_needed(C, omega, Ts: float, delay_cycles: int = 0) -> np.ndarray:
    """b(w) for the law C(e^(jwT)) applied ``delay_cycles`` samples late  # Colgate and Schenkel, with z^-d"""
    th = np.asarray(omega, dtype=float) * Ts
    return Ts / (2.0 * (1.0 - np.cos(th))) * np.real((1.0 - np.exp(-1j * th)) * np.exp(-1j * delay_cycles * th) * np.asarray(C))


def passive_interval(C_fixed, C_per_unit, omega, Ts: float, delay_cycles: int, b: float) -> tuple[float, float]:
    """(lo, hi): the values x of one gain for which C = C_fixed + x C_per_unit is passive with the
    physical damping ``b`` (b(w) < b at every w of the grid), or (nan, nan) if none is."""
    slack = b - delayed_damping_needed(C_fixed, omega, Ts, delay_cycles)
    g = delayed_damping_needed(C_per_unit, omega, Ts, delay_cycles)
    flat, up, down = np.abs(g) < 1e-300, g >= 1e-300, g <= -1e-300
    if np.any(slack[flat] <= 0):  # (where the gain does not act, the rest must already be passive)
        return math.nan, math.nan
    hi = float(np.min(slack[up] / g[up])) if up.any() else math.inf
    lo = float(np.max(slack[down] / g[down])) if down.any() else -math.inf
    return (lo, hi) if lo < hi else (math.nan, math.nan)


@dataclass(frozen=True)
class SampledAxis:
    """One axis of a law: its sample time, the fractional filter's response H(e^(jwT)) and DC gain
    H(1) (from :mod:`~kdhd_drake.core.discretizations`), and the law's name (KDHDc subtracts
    H(1) HD from K: eq. 24)."""

    law: str
    Ts: float
    H: np.ndarray  # at :attr:`omega`
    dc_gain: float
    omega: np.ndarray

    @classmethod
    def of_filter(cls, law: str, frac_filter, omega) -> SampledAxis:
        """The axis of ``law`` with the fractional filter ``frac_filter`` (a one-axis
        :class:`~kdhd_drake.core.discretizations.FractionalFilter`) at the frequencies ``omega``."""
        H = np.asarray(frac_filter.frequency_response(omega)).reshape(len(omega), -1)[:, 0]
        return cls(law, frac_filter.Ts, H, frac_filter.dc_gain(), np.asarray(omega, dtype=float))

    def parts(self, K: float, D: float, HD: float, free: str):
        """(C with the ``free`` gain at 0, C per unit of it) at :attr:`omega`  # eqs. 6, 10, 24 sampled"""
        dz = (1.0 - np.exp(-1j * self.omega * self.Ts)) / self.Ts  # the backward difference's response
        terms = law_terms(self.law)
        frac, comp = terms.half_derivative, terms.compensated

        def C(K, D, HD):
            return (K - (self.dc_gain * HD if comp else 0.0)) + D * dz + (HD * self.H if frac else 0.0)

        zero = {"K": (0.0, D, HD), "D": (K, 0.0, HD), "HD": (K, D, 0.0)}[free]
        unit = {"K": (1.0, 0.0, 0.0), "D": (0.0, 1.0, 0.0), "HD": (0.0, 0.0, 1.0)}[free]
        base = C(*zero)
        per_unit = C(*unit) - C(0.0, 0.0, 0.0)
        return base, per_unit


def z_width(axis: SampledAxis, K_values, b: float, delay_cycles: int = 0, D: float = 0.0, HD: float = 0.0,
            free: str = "D") -> np.ndarray:
    """The passive region in the (K, ``free``) plane: for each K of ``K_values`` the interval
    [lo, hi] of the free gain (``D``, the others at HD; or ``HD``, at D) rendered passively with the
    physical damping ``b`` and ``delay_cycles`` of delay; rows (K, lo, hi), nan where none is."""
    if free not in ("D", "HD"):
        raise ConfigError("free", free, "D or HD: the gain whose passive interval is drawn against K")
    if not (isinstance(delay_cycles, int) and delay_cycles >= 0):
        raise ConfigError("--delay", delay_cycles, "a whole number of samples >= 0")
    rows = []
    for K in np.asarray(K_values, dtype=float):
        base, per_unit = axis.parts(K, D, HD, free)
        lo, hi = passive_interval(base, per_unit, axis.omega, axis.Ts, delay_cycles, b)
        rows.append((K, lo, hi))
    return np.array(rows)


def spring_damper_bound(K: float, B: float, Ts: float, delay_cycles: int = 0) -> float:
    """The physical damping a sampled spring and (backward-difference) damper need: Colgate and
    Brown's K T/2 + |B| without delay; with d cycles on the spring alone K T (d + 1/2)  # the Z-width's closed forms"""
    if delay_cycles == 0:
        return K * Ts / 2.0 + abs(B)
    if B != 0.0:
        raise ValueError("the closed form with a delay is the spring's alone (B = 0)")
    return K * Ts * (delay_cycles + 0.5)
