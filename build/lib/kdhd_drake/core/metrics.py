"""Performance metrics of Section 5.2 (Table 3), as plain functions of sampled signals (no Drake).

Inputs are SI (s, m, N); the Table 3 units (mm, mm s, N^2 s) are applied by :func:`table3_metrics`.
"""

from __future__ import annotations

import numpy as np


def max_abs(signal) -> np.ndarray:
    """Per-column maximum absolute value (e.g. tau_i,max [N], e_max [m])."""
    return np.max(np.abs(np.asarray(signal, dtype=float)), axis=0)


def max_positive(signal) -> np.ndarray:
    """Per-column largest value (the 'largest positive tau_1' reading of Table 3)."""
    return np.max(np.asarray(signal, dtype=float), axis=0)


def total_effort(t, tau, held: bool = True) -> float:
    """E_tot = sum_i int_0^T tau_i^2 dt  # eq. 23

    ``held=True``: tau is a zero-order-hold signal whose sample k holds on [t_k, t_{k+1}), so the
    integral is exact as a left Riemann sum over the samples. ``held=False``: trapezoidal rule.
    """
    t = np.asarray(t, dtype=float)
    sq = np.sum(np.asarray(tau, dtype=float).reshape(len(t), -1) ** 2, axis=1)
    dt = np.diff(t)
    if held:
        return float(np.sum(sq[:-1] * dt))
    return float(np.sum(0.5 * (sq[1:] + sq[:-1]) * dt))


def integral_absolute_error(t, error) -> np.ndarray:
    """IAE = int |x_d - x| dt per column, trapezoidal rule [m s]."""
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(error, dtype=float)).reshape(len(t), -1)
    return np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t)[:, None], axis=0)


def settling_time(t, error, band: float, t_from: float, t_to: float | None = None) -> np.ndarray:
    """Time after ``t_from`` at which |error| enters ``band`` for good (within [t_from, t_to]).

    Per column. The crossing is located by linear interpolation between the last sample outside
    the band and the next one. Returns 0 where the error never leaves the band after ``t_from``,
    and NaN where it is still outside the band at ``t_to``.
    """
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(error, dtype=float)).reshape(len(t), -1)
    t_to = t[-1] if t_to is None else t_to
    window = (t >= t_from - 1e-12) & (t <= t_to + 1e-12)
    tw, aw = t[window], a[window]
    out = np.empty(a.shape[1])
    for j in range(a.shape[1]):
        outside = np.flatnonzero(aw[:, j] > band)
        if outside.size == 0:
            out[j] = 0.0
            continue
        k = outside[-1]
        if k == len(tw) - 1:
            out[j] = np.nan
            continue
        a0, a1 = aw[k, j], aw[k + 1, j]
        frac = (a0 - band) / (a0 - a1) if a0 != a1 else 1.0
        out[j] = tw[k] + frac * (tw[k + 1] - tw[k]) - t_from
    return out


TABLE3_COLUMNS = ["tau1_max_N", "tau2_max_N", "tau3_max_N", "E_tot_N2s", "emax_x_mm", "emax_y_mm",
                  "emax_z_mm", "iae_x_mm_s", "iae_y_mm_s", "iae_z_mm_s", "ts_x_s", "ts_y_s", "ts_z_s"]


def table3_metrics(t, x_d, x, tau, t_ramp: float, t_stop: float, displacement: float = 0.1,
                   band_fraction: float = 0.02, tau1_reading: str = "max_abs") -> dict:
    """The Table 3 row of one case A run (units of Table 3), plus the phase-3 settling times.

    Settling time: counted from the end of phase 1 (t_ramp) to within ``band_fraction`` of the
    commanded ``displacement`` (2% of 0.1 m = 2 mm) around the reference, searched in phase 2.
    ``ts3_*`` is the same after phase 3 (from 2 t_ramp + t_stop, searched in phase 4).
    ``tau1_reading``: "max_abs" (paper as written) or "max_positive" for the tau_1 column.
    """
    e = np.asarray(x_d) - np.asarray(x)
    band = band_fraction * displacement
    taus = max_abs(tau)
    if tau1_reading == "max_positive":
        taus[0] = max_positive(tau)[0]
    emax = max_abs(e) * 1e3
    iae = integral_absolute_error(t, e) * 1e3
    ts = settling_time(t, e, band, t_ramp, t_ramp + t_stop)
    ts3 = settling_time(t, e, band, 2 * t_ramp + t_stop, 2 * t_ramp + 2 * t_stop)
    values = [*taus, total_effort(t, tau), *emax, *iae, *ts]
    row = dict(zip(TABLE3_COLUMNS, (float(v) for v in values)))
    row.update({f"ts3_{a}_s": float(v) for a, v in zip("xyz", ts3)})
    return row
