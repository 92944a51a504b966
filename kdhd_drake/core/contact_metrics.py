"""Metrics of a contact, as plain functions of sampled signals (no Drake)."""

from __future__ import annotations

import numpy as np


def normal_force(F_W, n_W) -> np.ndarray:
    """F . n per sample: the contact force along the normal (from the object into the tool) [N]."""
    return np.einsum("ij,ij->i", np.asarray(F_W, dtype=float), np.asarray(n_W, dtype=float))


def contact_metrics(t, F_W, n_W, penetration, in_contact, band: float = 0.02, tail: float = 0.05) -> dict:
    """Peak normal force, its overshoot over the steady force, the contact losses after the first
    contact (bounces), the time from the first contact until the normal force stays within ``band``
    of its final value, and the steady normal force, tangential force and penetration (means over
    the last ``tail`` of the run). NaN where there is no contact at all."""
    t = np.asarray(t, dtype=float)
    Fn = normal_force(F_W, n_W)
    touching = np.asarray(in_contact) > 0.5
    nan = float("nan")
    if not np.any(touching):
        return {"first_contact_s": nan, "peak_normal_force_N": nan, "steady_normal_force_N": nan,
                "overshoot": nan, "bounces": 0, "settling_time_s": nan, "steady_penetration_mm": nan,
                "steady_tangential_force_N": nan}
    first = int(np.argmax(touching))
    end = t >= t[-1] - tail * (t[-1] - t[0])
    steady = float(np.mean(Fn[end]))
    F_t = np.asarray(F_W, dtype=float) - Fn[:, None] * np.asarray(n_W, dtype=float)
    after = touching[first:]
    bounces = int(np.sum(after[:-1] & ~after[1:]))  # contact -> no contact transitions
    peak = float(np.max(Fn[first:]))
    outside = np.flatnonzero(np.abs(Fn[first:] - steady) > band * abs(steady)) if steady != 0 else np.array([])
    settle = 0.0 if outside.size == 0 else float(t[first + min(outside[-1] + 1, len(after) - 1)] - t[first])
    return {"first_contact_s": float(t[first]), "peak_normal_force_N": peak, "steady_normal_force_N": steady,
            "overshoot": (peak - steady) / steady if steady > 0 else nan, "bounces": bounces,
            "settling_time_s": settle, "steady_penetration_mm": float(np.mean(np.asarray(penetration)[end])) * 1e3,
            "steady_tangential_force_N": float(np.mean(np.linalg.norm(F_t[end], axis=1)))}
