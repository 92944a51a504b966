"""Run one scenario and write its results: scenario.yaml, signals.csv, metrics.json, and a plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..core.metrics import integral_absolute_error, max_abs, table3_metrics, total_effort
from ..scenario.run import simulate
from ..scenario.schema import dump_scenario, load_scenario
from .outputs import atomic_write_text, ensure_writable_dir, write_csv, write_json


def steady_state_displacement(sig) -> tuple[np.ndarray, np.ndarray]:
    """(x - x_d at the last sample, the analytic static displacement), external coordinates [m, rad].

    Analytic: K^-1 F for KD and KDHDc, (K + W_alpha(n)/Ts^alpha HD)^-1 F for KDHD.
    """
    return -sig["e"][-1], sig.resolved.static_displacement()  # e = x_d - x (the yaw wrapped)


def run_metrics(sig) -> dict:
    """Metrics of any run: effort, errors, and the steady-state displacement against the analytic one."""
    s = sig.scenario
    e = sig["e"]
    final_disp, expected = steady_state_displacement(sig)
    out = {
        "scenario": s.name,
        "law": s.controller.law,
        "duration_s": float(sig.t[-1]),
        "tau_max_N": max_abs(sig["tau"]).tolist(),
        "E_tot_N2s": total_effort(sig.t, sig["tau"]),
        "e_max_mm": (max_abs(e) * 1e3).tolist(),
        "iae_mm_s": (integral_absolute_error(sig.t, e) * 1e3).tolist(),
        "final_displacement_mm": (final_disp * 1e3).tolist(),
        "static_displacement_expected_mm": (expected * 1e3).tolist(),
    }
    if e.shape[1] == 4:
        out["units_note"] = "the 4th coordinate is the yaw: its '_mm' entries are mrad (and mrad s)"
    out.update(sig.resolved.robot.run_metrics(sig))
    if s.trajectory.kind == "trapezoid" and e.shape[1] == 3:
        out["table3"] = table3_metrics(sig.t, sig["xd"], sig["x"], sig["tau"], s.trajectory.t_ramp,
                                       s.trajectory.t_stop, float(np.max(np.abs(s.trajectory.displacement_W))))
    return out


def steady_state_summary(sig) -> str:
    """One line: the run's final displacement beside the analytic static one [mm]."""
    disp, expected = steady_state_displacement(sig)
    return (f"{sig.scenario.controller.law:6s} displacement {np.round(disp * 1e3, 4)} mm, "
            f"analytic {np.round(expected * 1e3, 4)} mm")


def write_run(sig, out_dir) -> Path:
    """Write a run's scenario (as it ran, every key: ``kdhd-drake run`` runs it again), signals,
    metrics and plot into ``out_dir``."""
    from .plotting import plot_run

    out = ensure_writable_dir(out_dir)
    header, table = sig.columns()
    atomic_write_text(out / "scenario.yaml", dump_scenario(sig.scenario))
    write_csv(out / "signals.csv", header, table.tolist())
    write_json(out / "metrics.json", run_metrics(sig))
    plot_run(sig, out / "plot.png")
    return out


def run_scenario_file(path, out_dir) -> Path:
    ensure_writable_dir(out_dir)  # fail before simulating if the folder is unusable
    scenario = load_scenario(path)
    return write_run(simulate(scenario), out_dir)
